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

from eea.robot.model import Robot
from eea.robot.simparams import SimParams
from eea.rollout.base import (
    RolloutResult,
    check_batch,
    check_inputs,
    check_start,
    default_threads,
)

_P = ctypes.POINTER
_BADJOB = 2
"""eea_rollout's code for a job that does not fit the model (EEA_BADJOB in _fastloop.c)."""


_I32 = _P(ctypes.c_int32)
_F64 = _P(ctypes.c_double)


class _Job(ctypes.Structure):
    """Mirror of ``eea_job`` in _fastloop.c."""

    _fields_ = [
        ("n", ctypes.c_int32),
        ("steps", ctypes.c_int32),
        ("substeps", ctypes.c_int32),
        ("key", ctypes.c_int32),
        ("root", ctypes.c_int32),
        ("n_in", ctypes.c_int32),
        ("n_hidden", ctypes.c_int32),
        ("n_out", ctypes.c_int32),
        ("n_weights", ctypes.c_int32),
        ("off_w_in", ctypes.c_int32),
        ("off_b1", ctypes.c_int32),
        ("off_rec", ctypes.c_int32),
        ("off_out", ctypes.c_int32),
        ("off_b2", ctypes.c_int32),
        ("n_sensors", ctypes.c_int32),
        ("in_kind", _I32),
        ("in_adr", _I32),
        ("in_sensor", _I32),
        ("in_offset", _F64),
        ("in_scale", _F64),
        ("act_id", _I32),
        ("act_centre", _F64),
        ("act_half", _F64),
        ("n_fields", ctypes.c_int32),
        ("n_writes", ctypes.c_int32),
        ("write_column", _I32),
        ("write_code", _I32),
        ("write_index", _I32),
        ("write_aux", _I32),
        ("values", _F64),
        ("lags", _P(ctypes.c_int64)),
        ("weights", _F64),
        ("sensors", _F64),
        ("com", _F64),
        ("motors", _F64),
        ("unstable", _P(ctypes.c_int8)),
        ("nq_start", ctypes.c_int32),
        ("start", _F64),
        ("steps_inputs", ctypes.c_int32),
        ("inputs", _F64),
        ("health_on", ctypes.c_int32),
        ("health_zmin", ctypes.c_double),
        ("health_cos", ctypes.c_double),
        ("fell", _I32),
        ("held", _F64),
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
        self,
        robot: Robot,
        params: SimParams,
        controllers: np.ndarray,
        steps: int,
        start: np.ndarray | None = None,
        inputs: np.ndarray | None = None,
    ) -> RolloutResult:
        """Run one rollout per (simulator, controller) pair.

        Args:
            robot: the robot.
            params: the batch's simulators (field values and lags), batch B.
            controllers: (B, robot.shape.weights) controller genomes.
            steps: control steps.
            start: (B, nq) the positions each rollout starts from instead of the start
                keyframe's (its velocities kept; a recorded start pose), or None.
            inputs: (B, >= steps, inputs) what each network reads instead of what its
                simulator senses (a replay of recorded inputs: the estimation's ``drive =
                "replay"``); the result still holds what the simulator sensed. None: the
                closed loop.

        Returns:
            The rollouts' delivered sensors, centre-of-mass paths, instability flags and
            falls (each ends at its first fall, `eea.robot.health`).
        """
        weights = check_batch(robot, params, controllers)
        n = len(params)
        q0 = check_start(robot, n, start)
        given = check_inputs(robot, n, steps, inputs)
        wiring, shape = robot.wiring, robot.shape
        writes = robot.writes(params.table(robot))
        values = np.ascontiguousarray(params.values, dtype=np.float64)
        lags = np.ascontiguousarray(params.lags, dtype=np.int64)
        sensors = np.empty((n, steps, shape.inputs))
        motors = np.empty((n, steps, shape.outputs))
        com = np.empty((n, steps + 1, 3))
        unstable = np.zeros(n, dtype=np.int8)
        fell = np.full(n, -1, dtype=np.int32)
        health = robot.health
        model = robot.model
        held = None if robot.held is None else np.ascontiguousarray(robot.held, dtype=np.float64)
        keep = [  # the arrays the job points into live until the call returns
            np.ascontiguousarray(a, dtype=t)
            for a, t in (
                (wiring.in_kind, np.int32),
                (wiring.in_adr, np.int32),
                (wiring.in_sensor, np.int32),
                (wiring.in_offset, np.float64),
                (wiring.in_scale, np.float64),
                (wiring.act_id, np.int32),
                (wiring.act_centre, np.float64),
                (wiring.act_half, np.float64),
                (writes.column, np.int32),
                (writes.code, np.int32),
                (writes.index, np.int32),
                (writes.aux, np.int32),
            )
        ]
        i32, f64 = ctypes.c_int32, ctypes.c_double
        off = {k: v[0] for k, v in shape.offsets().items()}
        job = _Job(
            n=n,
            steps=steps,
            substeps=robot.spec.substeps,
            key=robot.stand_key,
            root=wiring.root,
            n_in=shape.inputs,
            n_hidden=shape.hidden,
            n_out=shape.outputs,
            n_weights=shape.weights,
            off_w_in=off["W_in"],
            off_b1=off["w_b1"],
            off_rec=off["W_rec"],
            off_out=off["W_out"],
            off_b2=off["w_b2"],
            n_sensors=wiring.n_sensors,
            in_kind=_ptr(keep[0], i32),
            in_adr=_ptr(keep[1], i32),
            in_sensor=_ptr(keep[2], i32),
            in_offset=_ptr(keep[3], f64),
            in_scale=_ptr(keep[4], f64),
            act_id=_ptr(keep[5], i32),
            act_centre=_ptr(keep[6], f64),
            act_half=_ptr(keep[7], f64),
            n_fields=values.shape[1],
            n_writes=len(writes.column),
            write_column=_ptr(keep[8], i32),
            write_code=_ptr(keep[9], i32),
            write_index=_ptr(keep[10], i32),
            write_aux=_ptr(keep[11], i32),
            values=_ptr(values, f64),
            lags=_ptr(lags, ctypes.c_int64),
            weights=_ptr(weights, f64),
            sensors=_ptr(sensors, f64),
            com=_ptr(com, f64),
            motors=_ptr(motors, f64),
            unstable=_ptr(unstable, ctypes.c_int8),
            nq_start=model.nq if q0 is not None else 0,
            start=_ptr(q0, f64) if q0 is not None else None,
            steps_inputs=given.shape[1] if given is not None else 0,
            inputs=_ptr(given, f64) if given is not None else None,
            health_on=int(health.on),
            health_zmin=health.z_min,
            health_cos=health.cos_tilt,
            fell=_ptr(fell, i32),
            held=_ptr(held, f64) if held is not None else None,
        )
        code = self._lib.eea_rollout(model._address, ctypes.byref(job), self.threads) if n else 0
        if code == _BADJOB:
            raise ValueError(
                "the compiled engine refused a job that does not fit the robot's model "
                "(network sizes, keyframe, root, input, actuator or field index, a "
                "negative lag, a start pose that is not finite, fewer replayed inputs than "
                "steps or an infinite stuck value)"
            )
        if code != 0:
            raise MemoryError("the compiled engine could not allocate its MuJoCo data")
        return RolloutResult(
            sensors=sensors, com=com, motors=motors, unstable=unstable > 0, fell=fell
        )
