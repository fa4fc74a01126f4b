"""Rollout throughput against MuJoCo's own open-loop ceiling (``eea bench``).

The ceiling is `mujoco.rollout` replaying, open loop, the very motor commands that the
closed-loop engine produced, on the same models from the same initial state: the same
physics work without the controller, the sensor lags and the recording. Both are timed
in the same process, interleaved, best of ``repeats``; the ratio is what matters (the
machines are shared and noisy).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from eea.config import Config
from eea.cycle.estimation import estimate
from eea.cycle.exploration import explore
from eea.cycle.problem import Problem
from eea.robot.model import Robot
from eea.robot.quadruped import ANGLE_SCALE
from eea.robot.simparams import SimParams, apply_to_model
from eea.rollout import Engine
from eea.runs.targets import SimulatedTarget, load_target
from eea.study.replicate import PRESETS

ENSEMBLE_K = PRESETS["robust"][1]["exploration"]["ensemble"]
"""Simulators per controller in the ``ensemble`` case: the robust preset's K."""


@dataclass(frozen=True)
class BenchRow:
    """One measurement.

    Attributes:
        engine: the engine's name.
        case: ``exploration`` (long rollouts, one simulator), ``ensemble`` (long
            rollouts, population x K simulators in one batch, as robust exploration runs
            them) or ``estimation`` (header rollouts, one simulator per candidate of 10
            rollouts).
        threads: threads used by both the engine and the ceiling.
        batch: rollouts per call.
        steps: control steps per rollout.
        engine_steps_per_s: closed-loop env-steps per second.
        ceiling_steps_per_s: `mujoco.rollout` open-loop env-steps per second.
        ratio: engine / ceiling.
    """

    engine: str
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


def workload(robot: Robot, case: str, batch: int, seed: int = 0) -> tuple[SimParams, np.ndarray]:
    """Simulators and controllers of a benchmark case.

    Args:
        robot: the robot.
        case: ``exploration``: every rollout in the default simulator; ``ensemble``:
            batch / K controllers, each in the same K = `ENSEMBLE_K` noisy simulators
            (genome-major, as `eea.cycle.exploration.explore` batches them); ``estimation``: a
            random simulator per group of 10 rollouts, as in the estimation phase.
        batch: rollouts.
        seed: seed of the random controllers and simulators.

    Returns:
        The batch's simulators and (batch, weights) controllers.
    """
    rng = np.random.default_rng(seed)
    nb, ns = len(robot.mass_bodies), robot.wiring.n_sensors
    controllers = rng.uniform(-1, 1, (batch, robot.shape.weights))
    if case == "exploration":
        return SimParams.default(robot, batch), controllers
    if case == "ensemble":
        n = batch // ENSEMBLE_K
        noise = np.abs(rng.normal(0.0, 0.1, (ENSEMBLE_K, nb)))
        members = SimParams(robot.default_masses + noise, rng.integers(0, 2, (ENSEMBLE_K, ns)))
        return members.tile(n), np.repeat(controllers[:n], ENSEMBLE_K, axis=0)
    groups = max(1, batch // 10)
    masses = robot.default_masses + rng.uniform(0, 3, (groups, nb))
    lags = rng.integers(0, 21, (groups, ns))
    per = -(-batch // groups)
    params = SimParams(np.repeat(masses, per, 0)[:batch], np.repeat(lags, per, 0)[:batch])
    return params, controllers


def measure(
    robot: Robot,
    engines: list[Engine],
    case: str,
    batch: int,
    steps: int,
    threads: int,
    repeats: int = 3,
) -> list[BenchRow]:
    """Time engines and the ceiling on one workload, interleaved, best of ``repeats``.

    The ceiling replays the motor commands of the first engine's rollouts.

    Args:
        robot: the robot.
        engines: engines, each already set to ``threads``.
        case: see `workload`.
        batch: rollouts per call.
        steps: steps per rollout.
        threads: thread count (for the ceiling and the rows).
        repeats: timings per side.

    Returns:
        One row per engine.
    """
    params, controllers = workload(robot, case, batch)
    unique, inverse = np.unique(params.masses, axis=0, return_inverse=True)
    models = [apply_to_model(robot, m) for m in unique]
    per_sim = [models[i] for i in np.ravel(inverse)]
    state = np.tile(_initial_state(robot.model), (batch, 1))
    datas = [mujoco.MjData(robot.model) for _ in range(max(threads, 1))]
    control = engines[0].rollout(robot, params, controllers, steps).motors * ANGLE_SCALE
    best = [np.inf] * len(engines)
    ceiling = np.inf
    with mj_rollout.Rollout(nthread=threads if threads > 1 else 0) as pool:
        for _ in range(repeats):
            for k, engine in enumerate(engines):
                t0 = time.perf_counter()
                engine.rollout(robot, params, controllers, steps)
                best[k] = min(best[k], time.perf_counter() - t0)
            t0 = time.perf_counter()
            pool.rollout(per_sim, datas, state, control)
            ceiling = min(ceiling, time.perf_counter() - t0)
    work = batch * steps
    return [
        BenchRow(e.name, case, threads, batch, steps, work / t, work / ceiling, ceiling / t)
        for e, t in zip(engines, best)
    ]


def run_bench(
    robot: Robot,
    make: Callable[[int], list[Engine]],
    threads: list[int],
    header: int = 20,
    steps: int = 1000,
    repeats: int = 3,
    long_header: int = 100,
) -> list[BenchRow]:
    """Measure every (thread count, workload) pair.

    Args:
        robot: the robot.
        make: the engines to measure for a thread count.
        threads: thread counts to try.
        header: estimation rollout length (the paper's header).
        steps: exploration rollout length.
        repeats: timings per side.
        long_header: a longer estimation rollout (the longer headers a noisy target may
            need), measured as a second estimation case.

    Returns:
        One row per engine and measurement.
    """
    rows = []
    for n in threads:
        engines = make(n)
        rows += measure(robot, engines, "exploration", 100, steps, n, repeats)
        rows += measure(robot, engines, "ensemble", 100 * ENSEMBLE_K, steps, n, repeats)
        rows += measure(robot, engines, "estimation", 1000, header, n, repeats)
        rows += measure(robot, engines, "estimation", 1000, long_header, n, repeats)
    return rows


@dataclass(frozen=True)
class PassTiming:
    """One pass at the paper's settings, timed, and the projection of a replication.

    Attributes:
        engine: the engine's name.
        threads: its threads.
        exploration_s: one exploration phase (1550 rollouts of 1000 steps).
        estimation_1_s: one estimation phase with 1 target recording.
        estimation_20_s: one estimation phase with 20 recordings.
        run_s: projected time of one 20-pass run (estimation time linear in recordings).
        replication_runs: runs in the projected replication.
        replication_h: projected hours of the replication on this machine.
    """

    engine: str
    threads: int
    exploration_s: float
    estimation_1_s: float
    estimation_20_s: float
    run_s: float
    replication_runs: int
    replication_h: float


def time_pass(robot: Robot, engine: Engine, runs: int = 50) -> PassTiming:
    """Time the phases of a pass at the paper's settings and project a replication.

    Args:
        robot: the robot.
        engine: the engine.
        runs: runs in the projected replication (the paper's 50).

    Returns:
        The timing.
    """
    config = Config()
    problem = Problem.build(config, robot)
    passes = config.run.passes
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    explore(problem, engine, SimParams.default(robot), rng)
    exploration = time.perf_counter() - t0
    target = SimulatedTarget(robot, load_target("paper"), engine)
    trials = [
        target.trial(g, config.exploration.steps)
        for g in rng.uniform(-1, 1, (passes, robot.shape.weights))
    ]
    timed = {}
    for c in (1, passes):
        t0 = time.perf_counter()
        estimate(problem, engine, trials[:c], rng)
        timed[c] = time.perf_counter() - t0
    slope = (timed[passes] - timed[1]) / (passes - 1)
    run_s = sum(exploration + timed[1] + slope * (p - 1) for p in range(1, passes + 1))
    return PassTiming(
        engine.name,
        engine.threads,
        exploration,
        timed[1],
        timed[passes],
        run_s,
        runs,
        runs * run_s / 3600,
    )


def format_rows(rows: list[BenchRow]) -> str:
    """The rows as a Markdown table."""
    head = (
        "| engine | case | threads | batch x steps | engine steps/s | ceiling steps/s | ratio |\n"
        "|---|---|---|---|---|---|---|"
    )
    lines = [
        f"| {r.engine} | {r.case} | {r.threads} | {r.batch} x {r.steps} | "
        f"{r.engine_steps_per_s:,.0f} | {r.ceiling_steps_per_s:,.0f} | {r.ratio:.3f} |"
        for r in rows
    ]
    return "\n".join([head, *lines])


def format_timing(t: PassTiming) -> str:
    """A pass timing and its projection, in words."""
    return (
        f"one pass at the paper's settings ({t.engine}, {t.threads} threads): exploration "
        f"{t.exploration_s:.1f} s, estimation {t.estimation_1_s:.2f} s with 1 recording and "
        f"{t.estimation_20_s:.1f} s with 20; one 20-pass run about {t.run_s / 60:.1f} min; "
        f"a replication of {t.replication_runs} runs about {t.replication_h:.1f} h"
    )


def as_dicts(items: list) -> list[dict[str, object]]:
    """Dataclasses as plain dicts (for ``--json``)."""
    return [asdict(r) for r in items]
