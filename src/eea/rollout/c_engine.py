"""The compiled engine: the whole closed loop in C (``_fastloop.c``), on a thread pool.

The C library is built at install time against the headers and ``libmujoco`` of the
installed ``mujoco`` wheel, and called through ctypes (which releases the GIL). Each
simulation runs its whole rollout in turn (network, lags, recording and ``mj_step``), as
MuJoCo's own ``mujoco.rollout`` does, so the controller costs next to nothing.

If the library is missing or cannot be loaded, `load_error` says why and
`eea.rollout.make_engine` falls back to the NumPy engine.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
from functools import cache
from pathlib import Path

import mujoco  # (also loads libmujoco, which the C library links against)
import numpy as np

from eea.robot import ANGLE_SCALE, N_BODIES, N_SENSORS, N_TOUCH, Robot
from eea.rollout.base import RolloutResult, check_batch, default_threads
from eea.simparams import SimParams

_P = ctypes.POINTER
_BADJOB = 2
"""eea_rollout's code for a job that does not fit the model (EEA_BADJOB in _fastloop.c)."""


class _Job(ctypes.Structure):
    """Mirror of ``eea_job`` in _fastloop.c."""

    _fields_ = [
        ("n", ctypes.c_int32),
        ("steps", ctypes.c_int32),
        ("substeps", ctypes.c_int32),
        ("key", ctypes.c_int32),
        ("root", ctypes.c_int32),
        ("body_ids", ctypes.c_int32 * N_BODIES),
        ("hip_qpos", ctypes.c_int32 * 4),
        ("touch_adr", ctypes.c_int32 * N_TOUCH),
        ("angle_scale", ctypes.c_double),
        ("default_masses", ctypes.c_double * N_BODIES),
        ("default_inertia", ctypes.c_double * (N_BODIES * 3)),
        ("masses", _P(ctypes.c_double)),
        ("lags", _P(ctypes.c_int64)),
        ("weights", _P(ctypes.c_double)),
        ("sensors", _P(ctypes.c_double)),
        ("com", _P(ctypes.c_double)),
        ("motors", _P(ctypes.c_double)),
        ("unstable", _P(ctypes.c_int8)),
    ]


def library_path() -> Path | None:
    """Where the compiled library lies, or None if it was not built."""
    here = Path(__file__).parent
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        candidate = here / f"_fastloop{suffix}"
        if candidate.exists():
            return candidate
    return None


@cache
def _load() -> tuple[ctypes.CDLL | None, str]:
    path = library_path()
    if path is None:
        return None, "the compiled engine was not built at install time"
    try:
        lib = ctypes.CDLL(str(path))  # libmujoco is already loaded by `import mujoco`
    except OSError as err:
        return None, f"the compiled engine cannot be loaded: {err}"
    lib.eea_rollout.argtypes = [ctypes.c_void_p, _P(_Job), ctypes.c_int]
    lib.eea_rollout.restype = ctypes.c_int
    lib.eea_job_size.restype = ctypes.c_int
    lib.eea_quiet_warnings.restype = None
    if lib.eea_job_size() != ctypes.sizeof(_Job):
        return None, "the compiled engine does not match this version of eea (rebuild it)"
    return lib, ""


def _silent(message: str) -> None:
    """A MuJoCo warning handler that drops the message (instability is counted anyway)."""


def quiet_mujoco_warnings() -> bool:
    """Stop MuJoCo printing warnings and writing MUJOCO_LOG.TXT, whatever the engine.

    Every engine calls it when it is made (not ``import eea``): a warning printed on
    stdout would corrupt ``eea target``'s JSON, and instability is flagged per rollout
    from MuJoCo's warning counters, which the handler does not touch. With the compiled
    library the handler is a C function; without it, ``mujoco.set_mju_user_warning``
    installs a Python one.

    Returns:
        Whether the C handler was installed.
    """
    lib, _ = _load()
    if lib is not None:
        lib.eea_quiet_warnings()
    else:
        mujoco.set_mju_user_warning(_silent)
    return lib is not None


def load_error() -> str:
    """Why the compiled engine is unavailable, or '' if it loads."""
    return _load()[1]


def _ptr(a: np.ndarray, ctype: type) -> ctypes._Pointer:  # type: ignore[type-arg]
    return a.ctypes.data_as(_P(ctype))


class CEngine:
    """Closed-loop rollouts in C, one simulation per task on ``threads`` threads.

    Args:
        threads: threads (0: every core).

    Raises:
        RuntimeError: if the compiled library is unavailable (see `load_error`).
    """

    name = "c"

    def __init__(self, threads: int = 0) -> None:
        self.threads = threads if threads > 0 else default_threads()
        self._lib, why = _load()
        if self._lib is None:
            raise RuntimeError(why)
        quiet_mujoco_warnings()

    def rollout(
        self, robot: Robot, params: SimParams, controllers: np.ndarray, steps: int
    ) -> RolloutResult:
        """Run one rollout per (simulator, controller) pair.

        Args:
            robot: the robot.
            params: the batch's simulators (masses and lags), batch B.
            controllers: (B, 68) controller genomes.
            steps: control steps.

        Returns:
            The rollouts' delivered sensors, centre-of-mass paths and instability flags.
        """
        weights = check_batch(params, controllers)
        n = len(params)
        masses = np.ascontiguousarray(params.masses, dtype=np.float64)
        lags = np.ascontiguousarray(params.lags, dtype=np.int64)
        sensors = np.empty((n, steps, N_SENSORS))
        motors = np.empty((n, steps, N_SENSORS))
        com = np.empty((n, steps + 1, 3))
        unstable = np.zeros(n, dtype=np.int8)
        model = robot.model
        job = _Job(
            n=n,
            steps=steps,
            substeps=robot.spec.substeps,
            key=robot.stand_key,
            root=int(robot.body_ids[0]),
            angle_scale=ANGLE_SCALE,
            masses=_ptr(masses, ctypes.c_double),
            lags=_ptr(lags, ctypes.c_int64),
            weights=_ptr(weights, ctypes.c_double),
            sensors=_ptr(sensors, ctypes.c_double),
            com=_ptr(com, ctypes.c_double),
            motors=_ptr(motors, ctypes.c_double),
            unstable=_ptr(unstable, ctypes.c_int8),
        )
        job.body_ids[:] = [int(i) for i in robot.body_ids]
        job.hip_qpos[:] = [int(i) for i in robot.hip_qpos]
        job.touch_adr[:] = [int(i) for i in robot.touch_adr]
        job.default_masses[:] = [float(m) for m in robot.default_masses]
        job.default_inertia[:] = [float(v) for v in model.body_inertia[robot.body_ids].ravel()]
        code = self._lib.eea_rollout(model._address, ctypes.byref(job), self.threads) if n else 0
        if code == _BADJOB:
            raise ValueError(
                "the compiled engine refused a job that does not fit the robot's model "
                "(actuator count, keyframe, body, joint or sensor index, or a negative lag)"
            )
        if code != 0:
            raise MemoryError("the compiled engine could not allocate its MuJoCo data")
        return RolloutResult(sensors=sensors, com=com, motors=motors, unstable=unstable > 0)
