"""A stuck sensor: read off the recordings, confirmed by the fit, simulated from then on.

A sensor that breaks can hold one reading (a touch switch welded shut, an encoder that
stopped). Its trials show it directly: a network input that holds one value over every
step of every trial after a change, where it did not in some trial before. A reading can
also hold for an innocent reason (a foot that a dead knee keeps in the air reads 0 all
through), so each such input is a candidate, and the diagnosis (`eea.cycle.diagnosis`)
keeps the one whose robot, that sensor stuck in the estimate from before the change,
reproduces the trials after it best, against every other single change it knows.

After a stuck sensor is named, the cycle simulates it (`with_stuck`, `Robot.stuck`: both
engines deliver the value at every step), so that exploration evolves controllers for a
robot whose foot no longer reports, and the estimation fits its trials without the error
a sensing simulator would add.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from eea.cycle.fault import STUCK, Diagnosis
from eea.cycle.problem import Problem
from eea.cycle.trial import Recording


def _readings(r: Recording, skip: int) -> np.ndarray:
    """(steps, inputs) a trial's readings after the lags can have reached them, to its fall."""
    end = r.fell if r.fell >= 0 else len(r.sensors)
    return r.sensors[skip:end]


def stuck_candidates(
    problem: Problem, before: list[Recording], after: list[Recording]
) -> list[tuple[str, float]]:
    """Every sensor whose input holds one value after the change and not before.

    Args:
        problem: the robot's wiring and ``[estimation] max_lag`` (steps skipped at the
            start of each trial: a lagged sensor delivers its old readings that long).
        before: trials from before the change.
        after: trials after it (at least one).

    Returns:
        (the sensor's name, its held value) of each, in wiring order: an input held over
        every step of every trial after the change, up to a fall (a fallen robot's
        later readings are zeros), that varied in some trial before.
    """
    skip = problem.config.estimation.max_lag + 1
    names = problem.robot.wiring.sensor_names
    held = [x for x in (_readings(r, skip) for r in after) if len(x) > 1]
    seen = [x for x in (_readings(r, skip) for r in before) if len(x) > 1]
    if not held:
        return []
    out = []
    for j, name in enumerate(names):
        value = held[0][0, j]
        if all((x[:, j] == value).all() for x in held) and any(np.ptp(x[:, j]) > 0 for x in seen):
            out.append((name, float(value)))
    return out


def with_stuck(problem: Problem, diagnosis: Diagnosis | None) -> Problem:
    """The problem whose robot has the diagnosed stuck sensor (`Robot.stuck`), or itself.

    A pass after a stuck sensor is named explores and estimates in it: its simulated
    network reads the stuck value, as the damaged robot's does (the estimation fits only
    trials after the change).
    """
    if diagnosis is None or diagnosis.kind != STUCK:
        return problem
    return stuck_problem(problem, diagnosis.name, diagnosis.value)


def stuck_problem(problem: Problem, name: str, value: float) -> Problem:
    """The problem whose robot has sensor ``name`` stuck at ``value``."""
    return dataclasses.replace(problem, robot=problem.robot.with_stuck(((name, value),)))
