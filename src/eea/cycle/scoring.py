"""The estimation's objective (SPEC §7): how well a candidate simulator reproduces the trials.

Every candidate re-enacts every recorded trial for ``header`` steps, from the trial's
recorded start pose, its network driven by its own simulated sensors (the paper's closed
loop) or by the inputs the target's network recorded (replay); the series are compared by
the rolling mean metric. Here too: the search guide over the continuous inputs, and the
per-trial fit of ``[[estimation.trial_parameters]]`` (`eea.cycle.trial_values`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eea.cycle.metrics import rolling_mean_fitness
from eea.cycle.problem import Problem
from eea.cycle.trial import Recording
from eea.cycle.trial_values import with_trial_values
from eea.robot.simparams import SimParams
from eea.robot.wiring import IN_TOUCH
from eea.rollout import Engine, RolloutResult
from eea.search.base import Evaluate, GuidedEvaluate


def start_poses(problem: Problem, recordings: list[Recording]) -> np.ndarray | None:
    """Where each trial's candidate rollouts start: (c, nq) positions, or None (the keyframe).

    With ``[estimation] start = "recorded"`` (the default) a trial whose recording carries
    the pose its target measured at the start starts there, the others from the start
    keyframe; None where no recording carries one (every rollout then starts from the
    keyframe, exactly as before recorded starts existed) or with ``start = "keyframe"``.

    Raises:
        ValueError: for a recorded pose whose length is not the model's ``nq``.
    """
    if problem.config.estimation.start != "recorded":
        return None
    if all(r.start is None for r in recordings):
        return None
    model = problem.robot.model
    key = problem.robot.start_qpos
    poses = [key if r.start is None else np.asarray(r.start, dtype=np.float64) for r in recordings]
    for i, q in enumerate(poses):
        if q.shape != (model.nq,):
            raise ValueError(
                f"target trial {i + 1}'s start pose has {q.size} values; the robot's model "
                f"has nq = {model.nq}"
            )
    return np.stack(poses)


def _reenactment(
    problem: Problem, engine: Engine, recordings: list[Recording]
) -> tuple[np.ndarray, tuple[int, int, bool], Callable[[SimParams, int], RolloutResult]]:
    """The trials as every scorer of candidates re-enacts them.

    The recorded series, the metric's settings, and a function that re-enacts every trial
    for ``header`` steps in each of n blocks of simulators.

    Returns:
        ((c, header, inputs) recorded series, (header, window, smoothed) for
        `rolling_mean_fitness`, ``reenact(params, n)``: params holds n * c simulators,
        trial-minor (block b, trial i at b * c + i); each block runs the c controllers
        from their start poses (`start_poses`), their networks reading the recorded inputs
        with ``drive = "replay"``).
    """
    est = problem.config.estimation
    controllers = np.stack([r.controller for r in recordings])  # (c, weights)
    actual = np.stack([r.sensors[: est.header] for r in recordings])  # (c, h, inputs)
    starts = start_poses(problem, recordings)
    replay = est.drive == "replay"

    def reenact(params: SimParams, n: int) -> RolloutResult:
        q0 = None if starts is None else np.tile(starts, (n, 1))
        given = np.tile(actual, (n, 1, 1)) if replay else None  # what the target's read
        tried = np.tile(controllers, (n, 1))
        return engine.rollout(problem.robot, params, tried, est.header, start=q0, inputs=given)

    return actual, (est.header, est.window, est.metric == "smoothed"), reenact


def estimation_fitness(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    trial_values: np.ndarray | None = None,
) -> Evaluate:
    """The estimation's fitness: (k, p) genomes -> ((k,) fitness, (k,) unstable).

    Each candidate runs every tried controller for ``header`` steps in one batched call,
    from the trial's recorded start pose (`start_poses`), and its delivered sensors are
    scored against the recordings by the rolling mean metric (SPEC §7). With
    ``[[estimation.trial_parameters]]`` each trial has its own values of those: the
    given (c, t) ``trial_values``, or where None the best on their grid for each genome
    and trial (the profile, `fit_trial_values`).
    """
    if problem.trials is not None and trial_values is None:

        def profiled(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            _, per_trial, unstable, _ = fit_trial_values(problem, engine, recordings, genomes)
            return per_trial.mean(axis=1), unstable

        return profiled
    score = _scorer(problem, engine, recordings, None, trial_values)  # no guide

    def evaluate(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        fitness, unstable, _ = score(genomes)
        return fitness, unstable

    return evaluate


def continuous_inputs(problem: Problem) -> np.ndarray | None:
    """The inputs the ``continuous`` guide scores: (n_in,) mask, or None for all of them.

    Every input but the binary touch readings; None where the robot has no touch input or
    nothing but touch inputs (the guide is then the fitness itself).
    """
    touch = problem.robot.wiring.in_kind == IN_TOUCH
    return ~touch if touch.any() and not touch.all() else None


def guided_fitness(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    trial_values: np.ndarray | None = None,
) -> GuidedEvaluate:
    """The estimation's fitness and its search guide, from the same rollouts.

    ``trial_values``: (c, t) each trial's trial parameters, held (`estimation_fitness`).

    Returns:
        (k, p) genomes -> ((k,) fitness, (k,) unstable, (k,) guide): the guide is the
        fitness itself with ``[estimation] guide = "fitness"``, and the rolling mean
        metric over the `continuous_inputs` alone with ``"continuous"``.
    """
    est = problem.config.estimation
    smooth = continuous_inputs(problem) if est.guide == "continuous" else None
    if problem.trials is not None and trial_values is None:

        def profiled(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            _, fit, unstable, guide = fit_trial_values(problem, engine, recordings, genomes, smooth)
            return fit.mean(axis=1), unstable, guide.mean(axis=1)

        return profiled
    return _scorer(problem, engine, recordings, smooth, trial_values)


def _scorer(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    smooth: np.ndarray | None,
    trial_values: np.ndarray | None = None,
) -> GuidedEvaluate:
    """Fitness, unstable flags and the metric over the inputs ``smooth`` (None: the fitness).

    ``trial_values``: (c, t) held values of the trial parameters (``problem.trials``;
    needed where it has any).
    """
    space, trials, c = problem.space, problem.trials, len(recordings)
    actual, metric, reenact = _reenactment(problem, engine, recordings)

    def evaluate(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = len(genomes)
        params = space.simulators(genomes).repeat(c)  # candidate-major: (k * c)
        if trials is not None:
            params = with_trial_values(params, trials, np.tile(trial_values, (k, 1)))
        result = reenact(params, k)
        observed = result.sensors.reshape(k, c, metric[0], -1)
        fitness = rolling_mean_fitness(actual, observed, *metric)
        if smooth is None:
            guide = fitness
        else:
            guide = rolling_mean_fitness(actual[..., smooth], observed[..., smooth], *metric)
        return fitness, result.unstable.reshape(k, c).any(axis=1), guide

    return evaluate


def _per_trial(
    actual: np.ndarray, observed: np.ndarray, metric: tuple[int, int, bool]
) -> np.ndarray:
    """Each trial's rolling mean fit: (c, h, i) recorded, (k, g, c, h, i) -> (k, g, c)."""
    c = len(actual)
    each = [
        rolling_mean_fitness(actual[i : i + 1], observed[:, :, i : i + 1], *metric)
        for i in range(c)
    ]
    return np.stack(each, axis=-1)


def _grid_fits(
    problem: Problem,
    reenact: Callable[[SimParams, int], RolloutResult],
    actual: np.ndarray,
    metric: tuple[int, int, bool],
    base: SimParams,
    values: np.ndarray,
    j: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every trial re-enacted at every grid value of trial parameter ``j``.

    Args:
        problem: the configuration (with ``trials``).
        reenact: `_reenactment`'s re-enactment of the trials.
        actual: (c, header, inputs) the recorded series (`_reenactment`'s).
        metric: `_reenactment`'s settings of the rolling mean metric.
        base: k * g * c simulators of the k genomes (genome, level, trial).
        values: (k, c, t) the trial values the other parameters are held at.
        j: the trial parameter whose grid is laid out.

    Returns:
        (k, g, c) each trial's fit, (k, g, c) whether its rollout went unstable, and
        (k, g, c, header, inputs) the re-enacted series.
    """
    trials = problem.trials
    assert trials is not None
    k, c, _ = values.shape
    g = trials.levels
    table = np.repeat(values[:, None], g, axis=1)  # (k, g, c, t)
    table[..., j] = trials.grid[j][None, :, None]
    result = reenact(with_trial_values(base, trials, table.reshape(-1, table.shape[-1])), k * g)
    observed = result.sensors.reshape(k, g, c, metric[0], -1)
    return _per_trial(actual, observed, metric), result.unstable.reshape(k, g, c), observed


def fit_trial_values(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    genomes: np.ndarray,
    guide_inputs: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each trial's best values of the trial parameters for each genome, on their grid.

    One parameter after the other (declaration order, the others held), every grid value
    for every trial in one batched call: ``levels`` rollouts per genome, trial and
    parameter. A trial's value is the grid value of its best fit over its own series; an
    unstable rollout is never chosen over a stable one.

    Args:
        problem: the configuration resolved on its robot (with ``trials``).
        engine: the rollout engine.
        recordings: the c trials.
        genomes: (k, p) genomes of the shared unknowns.
        guide_inputs: (inputs,) mask of the inputs the search guide scores
            (`continuous_inputs`), or None: the guide is the fitness.

    Returns:
        ((k, c, t) trial values, (k, c) each trial's fitness at them, (k,) whether any
        trial's chosen rollout went unstable, (k, c) each trial's guide at its own best
        grid values: the profile of the guide).
    """
    trials, space = problem.trials, problem.space
    if trials is None:
        raise ValueError("fit_trial_values needs [[estimation.trial_parameters]]")
    genomes = np.atleast_2d(genomes)
    k, c, g = len(genomes), len(recordings), trials.levels
    actual, metric, reenact = _reenactment(problem, engine, recordings)
    base = space.simulators(genomes).repeat(g * c)  # (k * g * c): genome, level, trial
    values = np.tile(trials.initial(c), (k, 1, 1))  # (k, c, t)
    fitness = np.full((k, c), -np.inf)
    guide = fitness
    unstable = np.zeros((k, c), bool)
    for j in range(len(trials.parameters)):
        per, bad, observed = _grid_fits(problem, reenact, actual, metric, base, values, j)
        rank = np.where(bad, -np.inf, np.nan_to_num(per, nan=-np.inf))
        best = rank.argmax(axis=1)  # (k, c)
        values[..., j] = trials.grid[j][best]
        fitness = np.take_along_axis(per, best[:, None], axis=1)[:, 0]
        unstable = np.take_along_axis(bad, best[:, None], axis=1)[:, 0]
        if guide_inputs is None:
            guide = fitness
        else:
            by = _per_trial(actual[..., guide_inputs], observed[..., guide_inputs], metric)
            ranked = np.where(bad, -np.inf, np.nan_to_num(by, nan=-np.inf))
            guide = ranked.max(axis=1)
    return values, fitness, unstable.any(axis=1), guide


def trial_profile(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    genome: np.ndarray,
    parameter: int = 0,
) -> np.ndarray:
    """Each trial's fit at every grid value of one trial parameter, for one genome.

    What `fit_trial_values` maximises, laid out whole: a diagnostic of how fine
    ``[estimation] trial_levels`` must be (a grid coarser than the fit's plateaus misses
    the truth's, docs/results/measurements §7). The other trial parameters are held at
    their nominal values.

    Args:
        problem: the configuration resolved on its robot (with ``trials``).
        engine: the rollout engine.
        recordings: the c trials.
        genome: (p,) or (1, p) the shared unknowns.
        parameter: which trial parameter (declaration order).

    Returns:
        (levels, c) trial i's rolling mean fit with the parameter at grid value l
        (``problem.trials.grid[parameter]``); -inf where the rollout went unstable.
    """
    trials, space = problem.trials, problem.space
    if trials is None:
        raise ValueError("trial_profile needs [[estimation.trial_parameters]]")
    if not 0 <= parameter < len(trials.parameters):
        raise ValueError(f"trial parameter {parameter} is not in [0, {len(trials.parameters)})")
    c = len(recordings)
    actual, metric, reenact = _reenactment(problem, engine, recordings)
    base = space.simulators(np.atleast_2d(genome)).repeat(trials.levels * c)
    held = trials.initial(c)[None]  # (1, c, t)
    fits, bad, _ = _grid_fits(problem, reenact, actual, metric, base, held, parameter)
    return np.where(bad[0], -np.inf, fits[0])
