"""What broke: the single change of the robot that explains the trials after a change.

After `eea.cycle.change` detects a change, the trials after it are trials of another
robot, but as a rule of one that differs from the robot before in one part: a motor died
or weakened, a sensor sticks, a foot slips. The diagnosis asks, of the estimate before the
change, which single change makes it reproduce the trials after it (the single-fault
assumption of fault diagnosis):

1. **A stuck sensor** is read off the recordings: a network input that holds one value
   over every step of every trial after the change (after the lags can have reached it)
   where it did not in some trial before is a candidate ``sensor_stuck`` at that value
   (`eea.cycle.stuck`), scored by how well the estimate with it stuck reproduces them;
2. each unknown of a **library** is swept over its range alone, every other
   value held at the estimate before the change: the declared unknowns
   (``[[estimation.parameters]]``; a gain, length or friction over its declared range
   widened to the library's for its kind, `widened`: a change lies outside the prior);
   for every actuator not declared, its gain in
   [0, 1.2] (a dead, weak or strong motor); and for every end segment (a body without
   children that `eea.robot.stretch` can shorten: a lower leg, a calf) not declared, its
   ``body_length`` in [0.05, 1] (a leg lost or shortened); and, where no friction is
   declared and the model's geoms share one, the friction of every contact in [0.1, 1.5]
   (the floor: a change of the *environment*, told apart from damage to the body by
   which candidate fits best, `eea.cycle.fault.environment`). Each candidate re-enacts the
   trials after the change for `DIAGNOSIS_HEADER` steps (longer than the estimation's
   header: a motor's failure shows in the walk more than in its first steps); the best
   fit names what broke,
   with the values that fit within the estimation's ``uncertainty_tolerance`` of it as its
   spread, and the fit of the unchanged estimate beside it. A stuck candidate that fits
   at least as well as the library's best is named instead.

The diagnosis is reported (passes.csv ``change_diagnosis``, the status line) for the user
to read, and to declare; it never changes the estimate. Where it names a change the
declared unknowns cannot express (an actuator's gain or a segment's length no unknown
names, or a declared one beyond its declared range), the next pass
explores in the simulator it found instead (`damaged_exploration`): the estimate from
before the change with that one change, the robot as the trials after the change show it.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from eea.cycle.change import ChangeCheck, fitted
from eea.cycle.fault import STUCK, Diagnosis
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.cycle.state import CycleState
from eea.cycle.stuck import stuck_candidates, stuck_problem
from eea.cycle.trial import Recording
from eea.robot.contacts import EVERY_GEOM
from eea.robot.parameters import Parameter
from eea.robot.simparams import EstimationSpace, make_space
from eea.robot.stretch import LENGTH_MIN, length_writes
from eea.rollout import Engine

DIAGNOSIS_HEADER = 100
"""Steps of each trial after the change that a candidate re-enacts (at most the trial's)."""
GRID = 25
"""Values swept over each continuous unknown's range (ends included)."""
REFINE = 3
"""The continuous unknowns whose sweep fits best that are swept again, finer."""
FINE = 13
"""Values of the finer sweep: between the grid's neighbours of the best value (ends included)."""
GAIN_RANGE = (0.0, 1.2)
"""The library's range of an actuator's gain factor (0: dead; 1: as in the model)."""
LENGTH_RANGE = (LENGTH_MIN, 1.0)
"""The library's range of an end segment's length factor (1: as in the model)."""
FRICTION_RANGE = (0.1, 1.5)
"""The library's range of the contacts' sliding friction (ice to rubber on concrete)."""


def end_segments(model: mujoco.MjModel) -> tuple[str, ...]:
    """The named bodies without children that ``body_length`` can shorten, in model order."""
    parents = set(model.body_parentid[1:].tolist())
    out = []
    for b in range(1, model.nbody):
        name = model.body(b).name
        if b in parents or not name:
            continue
        try:
            length_writes(model, b)
        except ValueError:
            continue
        out.append(name)
    return tuple(out)


LIBRARY_RANGES = {
    "actuator_gain": GAIN_RANGE,
    "body_length": LENGTH_RANGE,
    "geom_friction": FRICTION_RANGE,
}
"""The library's range of each kind it holds: a declared unknown of one of these kinds is
swept over its declared range widened to this one (`library`)."""


def widened(p: Parameter) -> Parameter:
    """A declared unknown as the library sweeps it: its range widened to the kind's.

    A change is, by nature, outside what the prior declared: a declared floor friction in
    [0.4, 1.2] cannot say an icy floor at 0.3, nor a declared servo gain in [0.5, 1.5] a
    dead motor (docs/results/measurements/damage, the Go1-sized robot's icy floor).
    """
    low, high = LIBRARY_RANGES.get(p.kind, (p.low, p.high))
    return dataclasses.replace(p, low=min(p.low, low), high=max(p.high, high))


def library(problem: Problem) -> tuple[Parameter, ...]:
    """The declared unknowns (`widened`), then the undeclared gains, lengths and floor.

    The candidates `diagnose` sweeps, in that order.
    """
    declared = tuple(widened(p) for p in problem.space.parameters)
    named = {(p.kind, p.name) for p in declared}
    model = problem.robot.model
    actuators = (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu))
    gains = tuple(
        Parameter("actuator_gain", name, *GAIN_RANGE, f"{name}_added")
        for name in actuators
        if name and ("actuator_gain", name) not in named
    )
    lengths = tuple(
        Parameter("body_length", name, *LENGTH_RANGE, f"{name}_added")
        for name in end_segments(model)
        if ("body_length", name) not in named
    )
    floor: tuple[Parameter, ...] = ()
    shared = len(np.unique(model.geom_friction[:, 0])) == 1
    if shared and not any(p.kind == "geom_friction" for p in declared):
        floor = (Parameter("geom_friction", EVERY_GEOM, *FRICTION_RANGE, "floor"),)
    return (*declared, *gains, *lengths, *floor)


def library_problem(
    problem: Problem, estimate: np.ndarray, trials: list[Recording]
) -> tuple[Problem, np.ndarray]:
    """The problem over the library's space, re-enacting `DIAGNOSIS_HEADER` steps of ``trials``.

    Args:
        problem: the run's problem.
        estimate: (p,) the decoded estimate from before the change.
        trials: the trials it will score (each at least the metric's window long).

    Returns:
        (that problem, (q,) the estimate with every library value at the model's).
    """
    space: EstimationSpace = make_space(problem.robot, library(problem))
    base = np.concatenate([np.asarray(estimate, np.float64), space.model_values[len(estimate) :]])
    steps = min(len(r.sensors) for r in trials)
    config = problem.config.replace("estimation", header=min(DIAGNOSIS_HEADER, steps))
    return dataclasses.replace(problem, config=config, space=space, trials=None), base


def score_in(problem: Problem, engine: Engine, after: list[Recording], genome: np.ndarray) -> float:
    """The estimation's fitness of one genome (1, g) on ``after`` (-inf: unstable)."""
    fitness, unstable = estimation_fitness(problem, engine, after)(genome)
    return -np.inf if bool(np.asarray(unstable)[0]) else float(np.asarray(fitness)[0])


def _grid(p: Parameter) -> np.ndarray:
    if p.integer:
        return np.arange(int(p.low), int(p.high) + 1, dtype=np.float64)
    return np.linspace(p.low, p.high, GRID)


def diagnose(
    problem: Problem,
    engine: Engine,
    estimate: np.ndarray,
    before: list[Recording],
    after: list[Recording],
) -> Diagnosis | None:
    """What broke: a stuck reading or a single change of the library, the best fit.

    Args:
        problem: the run's problem (its unknowns, robot and estimation settings).
        engine: the rollout engine.
        estimate: (p,) the decoded estimate from before the change, one value per
            declared unknown (passes.csv's order).
        before: trials from before the change (for the stuck-sensor candidates).
        after: the trials after it (none: no diagnosis).

    Returns:
        The diagnosis, or None without trials after the change (longer than the metric's
        window).
    """
    if not after:
        return None
    candidates = stuck_candidates(problem, before, after)
    window = problem.config.estimation.window
    after = [r for r in after if len(r.sensors) >= window]  # a trial that fell at once: none
    if not after:
        if candidates:  # nothing to fit: the readings alone say it
            name, value = candidates[0]
            return Diagnosis(STUCK, name, value, value, value)
        return None
    params = library(problem)
    wide, base = library_problem(problem, estimate, after)
    space = wide.space
    score = estimation_fitness(wide, engine, after)

    def sweep(grids: list[tuple[int, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, q) candidates each changing one unknown, their owners, their fitness."""
        values = np.repeat(base[None], sum(len(g) for _, g in grids), axis=0)
        owner = np.concatenate([np.full(len(g), k) for k, g in grids])
        row = 0
        for k, g in grids:
            values[row : row + len(g), k] = g
            row += len(g)
        fitness, unstable = score(space.encode(values))
        fitness = np.where(np.asarray(unstable, bool), -np.inf, np.asarray(fitness, np.float64))
        return values, owner, fitness

    unchanged = sweep([(0, base[:1])])[2][0]
    grids = [_grid(p) for p in params]
    values, owner, fitness = sweep(list(enumerate(grids)))
    # Refine the REFINE best unknowns between their best value's neighbours on the grid: a
    # chaotic walk is reproduced by a value near the truth, not by one 0.04 of a range off.
    ranked = sorted(range(len(params)), key=lambda k: -fitness[owner == k].max())
    fine = []
    for k in [k for k in ranked if not params[k].integer][:REFINE]:
        g = grids[k]
        j = int(np.argmax(fitness[owner == k]))
        fine.append((k, np.linspace(g[max(j - 1, 0)], g[min(j + 1, len(g) - 1)], FINE)))
    if fine:
        more = sweep(fine)
        values, owner, fitness = (
            np.concatenate([a, b]) for a, b in zip((values, owner, fitness), more)
        )
    best = int(np.argmax(fitness))
    genome = space.encode(base[None])
    stuck = [
        score_in(stuck_problem(wide, name, v), engine, after, genome) for name, v in candidates
    ]
    if stuck and max(stuck) >= fitness[best]:  # the first of the best, in wiring order
        name, v = candidates[int(np.argmax(stuck))]
        return Diagnosis(STUCK, name, v, v, v, max(stuck), float(unchanged))
    k = int(owner[best])
    tolerance = problem.config.estimation.uncertainty_tolerance
    close = values[(owner == k) & (fitness >= fitness[best] - tolerance), k]
    p = params[k]
    return Diagnosis(
        p.kind,
        p.name,
        float(values[best, k]),
        float(close.min()),
        float(close.max()),
        float(fitness[best]),
        float(unchanged),
    )


def new_change(found: bool, since: int, at: int) -> bool:
    """Whether a pass's change check found a change other than the latest one.

    A retest whose reference trial (``since - 1``) lies before the retest that found the
    latest change (trial ``at``; 0: none) finds that same change again: its reference, a
    trial of unknown side, was from before it.

    Args:
        found: whether the pass's check detected a change.
        since: the first trial the estimation fits after the pass (`ChangeCheck.since`).
        at: the retest that found the latest change before the pass (0: none).
    """
    return found and (not at or since - 1 >= at)


def explain(
    problem: Problem,
    engine: Engine,
    recordings: tuple[Recording, ...],
    since: int,
    skipped: frozenset[int],
    at: int,
    before: np.ndarray | None,
) -> Diagnosis | None:
    """The diagnosis of the trials after the change that trial ``at``'s retest found.

    Args:
        problem: the run's problem.
        engine: the rollout engine.
        recordings: every trial so far, trial 1 first.
        since: the first trial the estimation fits (the ones before are from before).
        skipped: the retests finding no change (left out).
        at: the retest that found the latest change (0: none, no diagnosis).
        before: (p,) the decoded estimate from before it (None: no diagnosis).
    """
    if not at or before is None:
        return None
    known = fitted(recordings, at, skipped)
    return diagnose(problem, engine, before, list(recordings[: since - 1]), known)


def after_change(
    problem: Problem,
    engine: Engine,
    state: CycleState,
    check: ChangeCheck,
    every: tuple[Recording, ...],
) -> tuple[int, np.ndarray | None, Diagnosis | None]:
    """The pass's diagnosis, where a change has been found in it or before.

    It explains the trials known to be after the latest change (from the retest that
    found it on: the pass's own trial before that retest may be from before), skipped
    retests left out, starting from the estimate before that change. A change found again
    (`new_change`) keeps that change's first retest and estimate.

    Args:
        problem: the run's problem.
        engine: the rollout engine.
        state: the cycle before the pass.
        check: the pass's change check.
        every: every trial so far, the pass's included, trial 1 first.

    Returns:
        (the trial that found the latest change (0: none), (p,) the decoded estimate from
        before it (None: none), the diagnosis (None: no change yet)).
    """
    at, before = state.change_at, state.before_change
    if new_change(check.found, check.since, at) and state.best_estimate is not None:
        at, before = len(every), problem.space.decode(state.best_estimate)[0]
    return at, before, explain(problem, engine, every, check.since, check.skipped, at, before)


def state_diagnosis(problem: Problem, engine: Engine, state: CycleState) -> Diagnosis | None:
    """The diagnosis the last pass made: the state's, or made again from it (a resumed run).

    None before any change.
    """
    if state.change_diagnosis is not None:
        return state.change_diagnosis
    return explain(
        problem, engine, state.recordings, state.since, state.skipped, state.change_at,
        state.before_change,
    )  # fmt: skip


def damaged_exploration(
    problem: Problem, diagnosis: Diagnosis | None, state: CycleState
) -> tuple[Problem, np.ndarray, np.ndarray, np.ndarray | None] | None:
    """Where a pass explores after a change that the declared unknowns cannot express.

    Args:
        problem: the run's problem.
        diagnosis: the last pass's diagnosis (`state_diagnosis`).
        state: the cycle before the pass (its estimate from before the change, spreads).

    Returns:
        None where the diagnosis is missing, a stuck sensor (`with_stuck`) or one of the
        declared unknowns at a value within its declared range (the estimation itself can
        fit those); else (the problem over the library's space, (g,) the genome of the
        estimate before the change with the named change, (1, g) it again as the only
        candidate, (g,) the spreads with 0 for the named change and the library's own
        genes).
    """
    if diagnosis is None or diagnosis.kind == STUCK or state.before_change is None:
        return None
    params = library(problem)
    declared = problem.space.parameters
    n = len(declared)
    k = next(
        i for i, q in enumerate(params) if (q.kind, q.name) == (diagnosis.kind, diagnosis.name)
    )
    if k < n and declared[k].low <= diagnosis.value <= declared[k].high:
        return None
    space = make_space(problem.robot, params)
    values = np.concatenate([state.before_change, space.model_values[n:]])
    values[k] = diagnosis.value
    genome = space.encode(values[None])[0]
    spreads = None
    if state.spreads is not None:
        spreads = np.concatenate([state.spreads, np.zeros(len(params) - n)])
        spreads[k] = 0.0  # the named change: its range may be wider than the declared one
    return dataclasses.replace(problem, space=space), genome, genome[None], spreads
