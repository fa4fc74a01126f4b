"""The algorithm against noisy targets: noise levels, and what a run got right (docs/spec.md §14).

A noise level scales one realistic noise model (`REALISTIC`: the sensors' N(0, 0.02), 1% of
touch samples flipped, 2 mm / 2 mrad of start jitter, the friction redrawn N(1, 0.05)
every trial) by a factor: 0 is the noise-free target, 3 the "high" level. `score_run`
reads a finished run in the loop and scores every pass against the target's truth: the
mean mass error, lags exact, the transfer ratio (target / predicted distance) and the
champion (the farthest trial so far); the champion's controller is then tried on the
noise-free target and on fresh noisy trials (measurement trials, numbered past the run's,
never shown to the algorithm) to tell its worth from its luck.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from eea.cycle.problem import Problem
from eea.rollout import Engine
from eea.runs.store import load_pass, read_passes
from eea.runs.target_noise import NoiseSpec
from eea.runs.targets import SimulatedTarget, TargetSpec, read_truth

REALISTIC = NoiseSpec(
    seed=0,
    sensor_sd=0.02,
    touch_flip=0.01,
    start_qpos_sd=0.002,
    parameters=(("geom_friction", "*", 0.05),),
)
"""The realistic level (issue "Real robots are noisy"): level 1."""

LEVELS: dict[str, float] = {"none": 0.0, "realistic": 1.0, "high": 3.0}
"""Named noise levels: factors on `REALISTIC`."""

CHECK_TRIALS_FROM = 100_001
"""Trial number of the first measurement trial (past any run's own trials)."""


def noise_at(level: float, seed: int = 0) -> NoiseSpec | None:
    """`REALISTIC` scaled by ``level`` (None for 0); the touch flips capped at 0.5."""
    if level == 0:
        return None
    r = REALISTIC
    return NoiseSpec(
        seed=seed,
        sensor_sd=r.sensor_sd * level,
        touch_flip=min(0.5, r.touch_flip * level),
        start_qpos_sd=r.start_qpos_sd * level,
        actuator_sd=r.actuator_sd * level,
        parameters=tuple((k, n, sd * level) for k, n, sd in r.parameters),
    )


def with_noise(spec: TargetSpec, level: float, seed: int = 0) -> TargetSpec:
    """A target with the noise of ``level`` (its name gains the level)."""
    return dataclasses.replace(spec, noise=noise_at(level, seed), name=f"{spec.name}@{level:g}")


def score_run(run: Path, problem: Problem, engine: Engine, checks: int = 5) -> dict[str, Any]:
    """Score a finished run in the loop against its (noisy) simulated target.

    Args:
        run: the run directory (its truth.toml is the target, noise included).
        problem: the run's configuration resolved on its robot.
        engine: the engine for the noise-free check of the champion.
        checks: fresh noisy trials of the champion (0: none).

    Returns:
        ``passes`` (per pass: ``mean_mass_error`` (kg), ``lags_exact``, ``ratio``
        (target / predicted distance), ``target_distance``, ``champion`` (the best target
        distance so far), ``estimate_status``), and for the last pass's champion:
        ``champion_pass``, ``champion_clean`` (its distance on the noise-free target),
        ``champion_checks`` (its distances on ``checks`` fresh noisy trials).
    """
    spec = read_truth(run)
    if spec is None:
        raise ValueError(f"{run} has no truth.toml: only simulated targets can be scored")
    space = problem.space
    truth = spec.truth(problem.robot, space)
    rows = read_passes(run)
    passes = []
    for row in rows:
        estimate = np.array([row[name] for name in space.names])
        err = np.abs(estimate - truth)
        predicted = row["predicted_distance"]
        passes.append(
            {
                "pass": int(row["pass"]),
                "mean_mass_error": float(err[space.is_mass].mean())
                if space.is_mass.any()
                else None,
                "lags_exact": bool((err[space.is_lag] == 0).all()),
                "ratio": float(row["target_distance"] / predicted) if predicted > 0 else None,
                "target_distance": float(row["target_distance"]),
                "champion": float(row["best_target_distance"]),
                "estimate_status": row.get("estimate_status"),
            }
        )
    best = int(rows[-1]["best_pass"])
    controller = load_pass(run, best)["controller"]
    steps = problem.config.exploration.steps
    clean = SimulatedTarget(problem.robot, dataclasses.replace(spec, noise=None), engine)
    out: dict[str, Any] = {
        "passes": passes,
        "champion_pass": best,
        "champion_trials": int(rows[-1].get("best_target_trials", 1)),
        "champion_clean": clean.trial(controller, steps).distance,
        "champion_checks": [],
    }
    if spec.noise is not None and spec.noise.active:
        noisy = SimulatedTarget(problem.robot, spec, engine)
        for k in range(checks):
            noisy.trials = CHECK_TRIALS_FROM + k - 1
            out["champion_checks"].append(noisy.trial(controller, steps).distance)
    return out
