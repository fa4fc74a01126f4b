"""Rollout throughput against MuJoCo's own open-loop ceiling (``eea bench``).

The ceiling is `mujoco.rollout` replaying, open loop, the very motor commands that the
closed-loop engine produced, on the same models from the same initial state: the same
physics work without the controller, the sensor lags and the recording. Both are timed
in the same process, interleaved, best of ``repeats``; the ratio is what matters (the
machines are shared and noisy).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from eea.controller import N_WEIGHTS
from eea.robot import ANGLE_SCALE, Robot
from eea.rollout import Engine
from eea.simparams import SimParams, apply_to_model


@dataclass(frozen=True)
class BenchRow:
    """One measurement.

    Attributes:
        case: ``exploration`` (long rollouts, one simulator) or ``estimation`` (header
            rollouts, one simulator per candidate).
        threads: threads used by both the engine and the ceiling.
        batch: rollouts per call.
        steps: control steps per rollout.
        engine_steps_per_s: closed-loop env-steps per second.
        ceiling_steps_per_s: `mujoco.rollout` open-loop env-steps per second.
        ratio: engine / ceiling.
    """

    case: str
    threads: int
    batch: int
    steps: int
    engine_steps_per_s: float
    ceiling_steps_per_s: float
    ratio: float


def _initial_state(model: mujoco.MjModel) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    return state


def measure(
    robot: Robot,
    engine: Engine,
    case: str,
    batch: int,
    steps: int,
    threads: int,
    repeats: int = 3,
    seed: int = 0,
) -> BenchRow:
    """Time the engine and the ceiling on one workload.

    Args:
        robot: the robot.
        engine: the engine, already set to ``threads``.
        case: ``exploration``: every rollout in the default simulator; ``estimation``:
            a random simulator per group of 10 rollouts, as in the estimation phase.
        batch: rollouts per call.
        steps: steps per rollout.
        threads: thread count (for the ceiling and the row).
        repeats: timings per side; the best is kept.
        seed: seed of the random controllers and simulators.

    Returns:
        The row.
    """
    rng = np.random.default_rng(seed)
    controllers = rng.uniform(-1, 1, (batch, N_WEIGHTS))
    if case == "exploration":
        params = SimParams.default(robot, batch)
    else:
        groups = max(1, batch // 10)
        masses = robot.default_masses + rng.uniform(0, 3, (groups, 9))
        lags = rng.integers(0, 21, (groups, 8))
        params = SimParams(
            np.repeat(masses, batch // groups + 1, 0)[:batch],
            np.repeat(lags, batch // groups + 1, 0)[:batch],
        )
    models = [apply_to_model(robot, m) for m in np.unique(params.masses, axis=0)]
    index = {tuple(m): models[i] for i, m in enumerate(np.unique(params.masses, axis=0))}
    per_sim = [index[tuple(m)] for m in params.masses]
    state = np.tile(_initial_state(robot.model), (batch, 1))
    datas = [mujoco.MjData(robot.model) for _ in range(max(threads, 1))]
    result = engine.rollout(robot, params, controllers, steps)
    control = result.motors * ANGLE_SCALE
    engine_best = ceiling_best = np.inf
    with mj_rollout.Rollout(nthread=threads if threads > 1 else 0) as pool:
        for _ in range(repeats):
            t0 = time.perf_counter()
            engine.rollout(robot, params, controllers, steps)
            engine_best = min(engine_best, time.perf_counter() - t0)
            t0 = time.perf_counter()
            pool.rollout(per_sim, datas, state, control)
            ceiling_best = min(ceiling_best, time.perf_counter() - t0)
    work = batch * steps
    return BenchRow(
        case,
        threads,
        batch,
        steps,
        work / engine_best,
        work / ceiling_best,
        ceiling_best / engine_best,
    )


def run_bench(
    robot: Robot,
    make_engine: type,
    threads: list[int],
    header: int = 20,
    steps: int = 1000,
    repeats: int = 3,
) -> list[BenchRow]:
    """Measure every (thread count, workload) pair.

    Args:
        robot: the robot.
        make_engine: engine class, called with ``threads``.
        threads: thread counts to try.
        header: estimation rollout length.
        steps: exploration rollout length.
        repeats: timings per side.

    Returns:
        One row per measurement.
    """
    rows = []
    for n in threads:
        engine = make_engine(threads=n)
        rows.append(measure(robot, engine, "exploration", 100, steps, n, repeats))
        rows.append(measure(robot, engine, "estimation", 1000, header, n, repeats))
    return rows


def format_rows(rows: list[BenchRow]) -> str:
    """The rows as a Markdown table."""
    head = (
        "| case | threads | batch x steps | engine steps/s | ceiling steps/s | ratio |\n"
        "|---|---|---|---|---|---|"
    )
    lines = [
        f"| {r.case} | {r.threads} | {r.batch} x {r.steps} | {r.engine_steps_per_s:,.0f} | "
        f"{r.ceiling_steps_per_s:,.0f} | {r.ratio:.3f} |"
        for r in rows
    ]
    return "\n".join([head, *lines])


def rows_as_dicts(rows: list[BenchRow]) -> list[dict[str, object]]:
    """The rows as plain dicts (for ``--json``)."""
    return [asdict(r) for r in rows]
