"""Find what is missing: a difference nobody declared, added where it pays for itself.

Why (issue "Robots that differ in ways nobody declared"): where the declared unknowns
cannot explain the trials (a ``misfit`` the check confirmed, `eea.cycle.misfit`), the
estimate explains weaker servos or softer contacts with wrong masses, and exploration
evolves for that wrong robot. With ``[estimation] find_missing = "library"`` a confirmed
misfit makes the cycle look for one *addition* from `LIBRARY` (a servo's stiffness or
damping, an actuator's gear, armature, dry friction, contact softness: the kinds of
`eea.robot.reality`, on every entity of the kind or on one), written into the simulator's
model:

1. every candidate is swept over `SCREEN` values of its range, the declared unknowns held
   at the estimate and, separately, at the model's own values with the estimate's lags (a
   truth that is mostly the model), each trial scored on its own by the estimation's
   search guide (`per_trial`);
2. it *pays for itself* where, left one trial out at a time, the value best on the other
   trials fits the trial left out better than the simulator without it (from the start
   that fits the trials better) by more than `GAIN` on average (so a pass needs two trials): a
   candidate that only fits the trials used to fit it, or that only makes up for the
   model's own wrong masses, is never added;
3. the `SHORTLIST` with the largest such gains each get their value refined on finer grids
   (`_refined`), the declared unknowns estimated again with it and the value refined
   again; the one whose simulator then fits every trial best by the estimation's fitness
   is added, where that beats the estimate without it by `GAIN`; at most `MAX_ADDED`, and
   each later confirmed misfit refits the values of those added that are not estimated.

From the next pass on, the estimation and the exploration run in the model with the
additions (`augmented`, every digit kept), the declared unknowns on top, and each pass's
estimation refines their values with the declared unknowns (`gene`,
`eea.cycle.added_genes`); passes.csv ``added`` names them (``servo_kp * 56.078125``), and
``eea export`` writes them into the exported model.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness, guided_fitness
from eea.cycle.trial import Recording
from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import Parameter
from eea.robot.reality import Change, entities, model_value, reality
from eea.robot.writes import is_servo
from eea.rollout import Engine
from eea.search.base import ADDITION, pass_rng

LIBRARY: dict[str, tuple[float, float, bool]] = {
    # kind: (low, high, a factor of the model's own value)
    "servo_kp": (0.5, 1.2, True),
    "servo_kv": (0.25, 3.0, True),
    "joint_armature": (0.0, 0.06, False),
    "joint_frictionloss": (0.0, 0.5, False),
    "geom_solref": (0.01, 0.08, False),
    "actuator_gear": (0.5, 1.5, True),
}
"""The kinds an addition may be, with the range its value is searched over."""
ONE_BY_ONE = ("servo_kp", "servo_kv", "joint_frictionloss", "actuator_gear")
"""Kinds also tried on each entity alone (the others on every entity at once)."""
SCREEN = 33
"""Values a candidate is swept over: steps of 1/32 of its range, so that a value on the grid
lies within 1.6% of the range of any truth (9 values, steps of 1/8, came no nearer than
2.5% of its range to the Ant's gear, and the nearest paid nothing on the trial left out:
docs/results/measurements/misfit, "Why seed 2 finds it late")."""
GRID = 9
"""Values of each finer grid of the refinement (between two neighbours of the best)."""
GAIN = 1e-3
"""The mean held-out fitness gain an addition must bring (`STATUS_TOLERANCE`'s size)."""
MAX_ADDED = 2
"""Additions at most: a sparse explanation, not a second model."""
ROUNDS = 3
"""Finer grids a chosen value is refined over (each a quarter of the last one's width)."""
SHORTLIST = 3
"""Candidates that pay for themselves most, each given an estimation of its own."""
NEAR = 0.05
"""A candidate whose best value lies within this share of its range of the model's own
value is not one: it would tune the model, not say what it lacks."""


def as_change(kind: str, name: str, value: float) -> Change:
    """The addition of ``kind`` on ``name`` with ``value`` (contacts: damping ratio 1)."""
    return Change(kind, name, (value, 1.0) if kind == "geom_solref" else (value,))


def text(added: tuple[Change, ...]) -> str:
    """passes.csv's ``added``: ``KIND NAME VALUE`` per addition, joined by ``; ``.

    The value to its last bit, so a resumed run's model is the uninterrupted one's.
    """
    return "; ".join(f"{c.kind} {c.name} {float(c.value[0])!r}" for c in added)


def parse(value: object) -> tuple[Change, ...]:
    """The additions `text` wrote (empty or missing: none)."""
    if not isinstance(value, str) or not value.strip():
        return ()
    out = []
    for part in value.split(";"):
        kind, name, number = part.split()
        out.append(as_change(kind, name, float(number)))
    return tuple(out)


def library(robot: Robot) -> list[tuple[str, str, np.ndarray]]:
    """Every candidate on this robot: (kind, entity, (SCREEN,) values in the model's units)."""
    model = robot.model
    out = []
    for kind, (low, high, factor) in LIBRARY.items():
        names = entities(model, kind)
        if not names:
            continue
        for name in ["*", *(names if kind in ONE_BY_ONE and len(names) > 1 else [])]:
            scale = model_value(model, kind, names if name == "*" else [name]) if factor else 1.0
            if scale > 0:
                out.append((kind, name, np.linspace(low, high, SCREEN) * scale))
    return out


def gene(model: mujoco.MjModel, change: Change) -> Parameter | None:
    """The unknown an addition is from the pass after it was added, or None: a model edit.

    Every kind of `LIBRARY` is a field the engines write (`eea.robot.writes`), so the
    estimation refines an addition with the declared unknowns (`eea.cycle.added_genes`)
    and an exact addition fits like a declared one: a servo's kp or a motor's gear as
    ``actuator_gain`` (a factor; on actuators of that one type sharing one value), a
    servo's kv, a joint's armature or dry friction and the contacts' time constant as
    themselves (absolute; ``"*"`` writes every degree of freedom or geom, as the edit
    does). None where the write would not be the edit: kv on an actuator that is not a
    servo, contacts whose damping ratio is not the 1 the edit writes.
    """
    kind, every = change.kind, change.name == "*"
    low, high, factor = LIBRARY.get(kind, (0.0, 0.0, False))
    if kind not in LIBRARY:
        return None
    label = f"added_{'all' if every else change.name}"
    if kind == "geom_solref":
        if not every or not (model.geom_solref[:, 1] == 1.0).all():
            return None
        return Parameter("geom_solref", "*", low, high, label)
    if kind.startswith("joint_"):
        return Parameter(kind, change.name, low, high, label)
    ids = list(range(model.nu)) if every else [model.actuator(change.name).id]
    servo = [is_servo(model, a) for a in ids]
    if not ids or servo != [kind != "actuator_gear"] * len(ids):
        return None
    if kind == "servo_kv":
        names = entities(model, kind) if every else [change.name]
        scale = model_value(model, kind, names)
        return Parameter("servo_kv", change.name, low * scale, high * scale, label)
    column = model.actuator_gainprm[ids, 0] if servo[0] else model.actuator_gear[ids, 0]
    if len(np.unique(column)) != 1 or not column[0] > 0 or not factor:
        return None
    return Parameter("actuator_gain", change.name, low, high, label)


def augmented(problem: Problem, added: tuple[Change, ...]) -> Problem:
    """The problem whose simulator has the additions written into its model."""
    if not added:
        return problem
    try:
        robot = reality(problem.robot, added, "[estimation] find_missing", exact=True)
    except ConfigError:  # a model the addition cannot take: the problem as it is
        return problem
    return dataclasses.replace(problem, robot=robot)


def per_trial(
    problem: Problem, engine: Engine, genomes: np.ndarray, trials: list[Recording]
) -> np.ndarray:
    """(s, c) the search guide of each genome on each trial alone (-inf: unstable).

    The guide (`guided_fitness`: the rolling mean metric over the continuous inputs) rather
    than the fitness: over a servo's kp or the contacts' softness the fitness is a
    staircase whose peak a grid misses, the guide a slope to it.
    """
    out = np.empty((len(genomes), len(trials)))
    for t, trial in enumerate(trials):
        _, unstable, guide = guided_fitness(problem, engine, [trial])(genomes)
        out[:, t] = np.where(np.asarray(unstable, bool), -np.inf, guide)
    return out


def held_out_gain(sweep: np.ndarray, base: np.ndarray) -> float:
    """The mean gain on a trial left out of the choice of the value, over every trial.

    Args:
        sweep: (g, c) each value's score on each trial (`per_trial`).
        base: (c,) the score without the candidate.
    """
    gains = []
    for t in range(sweep.shape[1]):
        rest = np.delete(sweep, t, axis=1).mean(axis=1)
        gains.append(sweep[int(np.argmax(rest)), t] - base[t])
    return float(np.mean(gains))


def _worlds(
    problem: Problem, others: tuple[Change, ...], kind: str, name: str, values: np.ndarray
) -> list[Problem | None]:
    """The problem with the other additions and one value of the candidate, per value.

    None where the model cannot take the value (`augmented` gave the problem back).
    """
    out: list[Problem | None] = []
    for v in values:
        wide = augmented(problem, (*others, as_change(kind, name, float(v))))
        out.append(None if wide is problem else wide)
    return out


def _sweep(
    problem: Problem,
    engine: Engine,
    candidate: tuple[tuple[Change, ...], str, str, np.ndarray],
    starts: np.ndarray,
    trials: list[Recording],
) -> np.ndarray:
    """(g, s, c) each value's `per_trial` score per start (s, p) and trial, others kept.

    ``candidate``: (the other additions, kind, entity, (g,) values).
    """
    worlds = _worlds(problem, *candidate)
    out = np.full((len(worlds), len(starts), len(trials)), -np.inf)
    for i, wide in enumerate(worlds):
        if wide is not None:
            out[i] = per_trial(wide, engine, starts, trials)
    return out


def _guide(
    problem: Problem,
    engine: Engine,
    candidate: tuple[tuple[Change, ...], str, str, np.ndarray],
    start: np.ndarray,
    trials: list[Recording],
) -> np.ndarray:
    """(g,) each value's search guide (`guided_fitness` over every trial) from (1, p) start."""
    out = np.full(len(candidate[3]), -np.inf)
    for i, wide in enumerate(_worlds(problem, *candidate)):
        if wide is not None:
            _, unstable, guide = guided_fitness(wide, engine, trials)(start)
            out[i] = -np.inf if bool(np.asarray(unstable)[0]) else float(np.asarray(guide)[0])
    return out


def _refined(
    problem: Problem,
    engine: Engine,
    candidate: tuple[tuple[Change, ...], str, str, np.ndarray],
    start: np.ndarray,
    trials: list[Recording],
) -> float:
    """The value the search guide likes best: ``values``, then `ROUNDS` finer grids.

    The estimation's fitness is a staircase over a servo's kp (binary touch readings: one
    value in a hundred fits exactly); the guide over the continuous inputs is a slope to
    it, so each round keeps the best value's neighbours and spreads `GRID` values between.
    """
    others, kind, name, values = candidate
    grid = np.asarray(values, np.float64)
    for _ in range(1 + ROUNDS):
        scores = _guide(problem, engine, (others, kind, name, grid), start, trials)
        i = int(np.argmax(scores))
        best = float(grid[i])
        grid = np.linspace(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)], GRID)
    return best


def _screen(
    problem: Problem,
    engine: Engine,
    kept: tuple[Change, ...],
    starts: np.ndarray,
    trials: list[Recording],
) -> list[tuple[float, str, str, np.ndarray, int]]:
    """Every candidate that pays for itself: (held-out gain, kind, entity, values, start).

    Best first; one row per candidate (its better start), none within `NEAR` of its range
    of the model's own value (a value the model has explains nothing).
    """
    fits = per_trial(augmented(problem, kept), engine, starts, trials)
    base = fits[int(np.argmax(fits.mean(axis=1)))]  # the better start's fit of each trial
    rows = []
    model = problem.robot.model
    for kind, name, values in library(problem.robot):
        if any((c.kind, c.name) == (kind, name) for c in kept):
            continue
        sweep = _sweep(problem, engine, (kept, kind, name, values), starts, trials)
        gains = [held_out_gain(sweep[:, s], base) for s in range(len(starts))]
        s = int(np.argmax(gains))
        best = values[int(np.argmax(sweep[:, s].mean(axis=1)))]
        own = model_value(model, kind, [name])
        if gains[s] > GAIN and abs(best - own) > NEAR * (values[-1] - values[0]):
            rows.append((gains[s], kind, name, values, s))
    return sorted(rows, key=lambda r: -r[0])


def find_missing(
    problem: Problem,
    engine: Engine,
    genome: np.ndarray,
    trials: list[Recording],
    added: tuple[Change, ...],
    seed: tuple[int, int] = (0, 0),
) -> tuple[Change, ...]:
    """The additions after a confirmed misfit: those kept refitted, and at most one more.

    The `SHORTLIST` candidates that pay for themselves most (`_screen`) each get their
    value (`_refined`), the declared unknowns estimated again with it (the pass's search
    from the pass's estimate) and the value refined at that estimate; the one whose
    simulator then fits every trial best is added, where it fits better by `GAIN` than
    the estimate without it.

    Args:
        problem: the run's problem, without additions.
        engine: the rollout engine.
        genome: (p,) the pass's estimate.
        trials: the trials the estimation fitted (two at least to add one).
        added: the additions so far.
        seed: (run seed, pass) for the estimations' generators.

    Returns:
        The additions for the next pass.
    """
    space = problem.space
    mostly_model = np.where(space.is_lag, genome, space.unchanged)  # the estimate's lags
    starts = np.vstack([genome[None], mostly_model[None]])
    kept = list(added)
    for i, change in enumerate(kept):  # refit what was added, the others held
        if gene(problem.robot.model, change) is not None:
            continue  # estimated with the declared unknowns (`eea.cycle.added_genes`)
        others = tuple(kept[:i] + kept[i + 1 :])
        key = (change.kind, change.name)
        values = next((v for k, n, v in library(problem.robot) if (k, n) == key), None)
        if values is not None:
            value = _refined(problem, engine, (others, *key, values), genome[None], trials)
            kept[i] = as_change(*key, value)
    if len(trials) < 2 or len(kept) >= MAX_ADDED:
        return tuple(kept)
    now = augmented(problem, tuple(kept))
    best, best_fit = None, float(estimation_fitness(now, engine, trials)(genome[None])[0][0])
    best_fit += GAIN
    for k, (_, kind, name, values, s) in enumerate(
        _screen(problem, engine, tuple(kept), starts, trials)[:SHORTLIST]
    ):
        candidate = (tuple(kept), kind, name, values)
        value = _refined(problem, engine, candidate, starts[s : s + 1], trials)
        wide = augmented(problem, (*kept, as_change(kind, name, value)))
        found = estimate(wide, engine, trials, pass_rng(*seed, ADDITION, k), starts[s])
        value = _refined(problem, engine, candidate, found.genome[None], trials)
        wide = augmented(problem, (*kept, as_change(kind, name, value)))
        fit = float(estimation_fitness(wide, engine, trials)(found.genome[None])[0][0])
        if fit > best_fit:
            best, best_fit = as_change(kind, name, value), fit
    return tuple(kept) if best is None else (*kept, best)


def missing_after(
    problem: Problem,
    engine: Engine,
    status: str,
    genome: np.ndarray,
    trials: list[Recording],
    added: tuple[Change, ...],
    seed: tuple[int, int] = (0, 0),
) -> tuple[Change, ...]:
    """The additions after a pass: `find_missing`'s after a confirmed misfit, else ``added``.

    Args:
        problem: the run's problem, without additions.
        engine: the rollout engine.
        status: the pass's status after the misfit check.
        genome: (p,) the pass's estimate.
        trials: the trials its estimation fitted.
        added: the additions so far.
        seed: (run seed, pass): the generators of `find_missing`'s estimations.
    """
    if problem.config.estimation.find_missing == "off" or status != "misfit":
        return added
    return find_missing(problem, engine, genome, trials, added, seed)
