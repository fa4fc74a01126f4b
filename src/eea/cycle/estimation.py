"""Estimation (SPEC §7): simulator changes that reproduce every recording.

Searched by the multistart search (`eea.search.multistart`) or the paper's GA; with the
best distinct estimates, each parameter's spread and whether the estimate can be trusted.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from eea.cycle.metrics import rolling_mean_fitness
from eea.cycle.problem import Problem
from eea.cycle.scoring import (
    continuous_inputs,
    estimation_fitness,
    fit_trial_values,
    guided_fitness,
)
from eea.cycle.trial import Recording
from eea.cycle.uncertainty import parameter_spreads
from eea.robot.simparams import EstimationSpace
from eea.rollout import Engine
from eea.search.base import Evaluate, GuidedEvaluate, SearchResult, run_search
from eea.search.ga import GeneticAlgorithm, evaluations_per_pass
from eea.search.multistart import BASIN, BUDGET_FACTOR, multistart_search
from eea.search.sparse import sparse_search

TOP_ESTIMATES = 10
"""Best distinct estimation genomes kept after each pass (at least K of an ensemble)."""


def distinct_best(keys: np.ndarray, m: int) -> np.ndarray:
    """Indices of the first ``m`` rows whose keys differ from every earlier kept row.

    Args:
        keys: (n, q) one key per genome, best genome first.
        m: how many to keep at most.

    Returns:
        (<= m,) indices in rank order.
    """
    kept: list[int] = []
    seen: set[bytes] = set()
    for i, row in enumerate(np.ascontiguousarray(keys)):
        key = row.tobytes()
        if key not in seen:
            seen.add(key)
            kept.append(i)
            if len(kept) == m:
                break
    return np.array(kept, dtype=np.intp)


def top_estimates(problem: Problem, result: SearchResult) -> np.ndarray:
    """The best distinct genomes of an estimation's final population, best first.

    Two genomes count as distinct where their decoded simulators differ (any parameter
    to 1e-3 of its unit, or any lag).

    Returns:
        (m, p) genomes, m <= max(TOP_ESTIMATES, ensemble).
    """
    space = problem.space
    values = space.decode(result.population)
    keys = np.where(space.is_lag, values, np.rint(values * 1000)).astype(np.int64)
    m = max(TOP_ESTIMATES, problem.config.exploration.ensemble)
    return result.population[distinct_best(keys, m)]


STATUS_TOLERANCE = 1e-3
"""Fitness drop that makes an estimate a misfit (`estimate_status`; 1 is a perfect fit)."""


def estimate_status(
    space: EstimationSpace,
    result: SearchResult,
    best_before: float,
    tolerance: float = STATUS_TOLERANCE,
    consistent: float = 1e-4,
    repeat: float = float("nan"),
) -> str:
    """Whether a pass's estimate can be trusted (passes.csv ``estimate_status``).

    * ``misfit``: its fitness on every recording so far is more than ``tolerance`` below
      the best fitness an earlier pass's estimate had on its own (fewer) recordings. On a
      simulated target the truth reproduces every trial exactly, whatever the trials, so
      a drop says the estimate cannot reproduce a new trial: it is wrong (a trapped
      search, or a difference the unknowns do not model). A noisy target reproduces no
      trial exactly, so once retests have measured how well the target reproduces itself
      (``repeat``: the fitness of one trial of a controller against another trial of the
      same controller, `repeat_fitness`), the rule is instead: more than ``tolerance``
      below ``repeat``, i.e. the estimate fits the trials worse than the robot fits
      itself, which noise cannot explain.
    * ``ambiguous``: another genome of the estimation's final population lies in another
      basin (a lag differs, or a continuous gene by more than `BASIN`, 5% of its range) and
      scores within ``consistent`` of the best (``[estimation] uncertainty_tolerance``,
      the margin of the spreads): the recordings cannot tell the two apart.
    * ``ok``: neither.

    Args:
        space: the estimation's space.
        result: the pass's estimation (its population best first, with fitness).
        best_before: the best estimation fitness of the earlier passes (-inf in pass 1).
        tolerance: the fitness drop of a misfit.
        consistent: the fitness margin within which two estimates fit alike.
        repeat: the target's repeat fitness so far (NaN: not measured, no retests).

    Returns:
        ``"misfit"``, ``"ambiguous"`` or ``"ok"`` (misfit first where both hold).
    """
    if np.isfinite(repeat):
        if result.fitness < repeat - tolerance:
            return "misfit"
    elif np.isfinite(best_before) and result.fitness < best_before - tolerance:
        return "misfit"
    g, f = np.atleast_2d(result.population), np.asarray(result.population_fitness, float)
    close = np.isfinite(f) & (f >= result.fitness - consistent)
    if close.any():
        lag = space.is_lag
        values = space.decode(g[close])
        best = space.decode(result.genome)[0]
        other_lags = (values[:, lag] != best[lag]).any(axis=1)
        far = (np.abs(g[close][:, ~lag] - np.clip(result.genome[~lag], -1, 1)) > BASIN).any(axis=1)
        if (other_lags | far).any():
            return "ambiguous"
    return "ok"


def repeat_fitness(problem: Problem, trials: list[Recording]) -> float:
    """How well a target reproduces itself: trials of one controller scored against each other.

    The mean over every pair of the rolling mean metric of one trial's series against the
    other's, over the estimation's header; NaN for fewer than two trials. A deterministic
    target gives exactly 1; on a noisy one it bounds what a simulator can be asked to fit.

    Args:
        problem: the configuration (``[estimation] header``, ``window``).
        trials: recordings of one controller (its first trial and its retests).
    """
    est = problem.config.estimation
    scores = [
        float(
            rolling_mean_fitness(
                a.sensors[None], b.sensors[None], est.header, est.window, est.metric == "smoothed"
            )
        )
        for i, a in enumerate(trials)
        for b in trials[i + 1 :]
    ]
    return float(np.mean(scores)) if scores else float("nan")


def estimate_spreads(
    problem: Problem, engine: Engine, recordings: list[Recording], genome: np.ndarray
) -> tuple[np.ndarray, int]:
    """Each parameter's spread around an estimate (`eea.cycle.uncertainty`): (p,), evaluations."""
    return parameter_spreads(
        estimation_fitness(problem, engine, recordings),
        genome,
        problem.space,
        problem.config.estimation.uncertainty_tolerance,
    )


def _searched(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    evaluate: Evaluate,
) -> Evaluate | GuidedEvaluate:
    """What the multistart moves evaluate: the fitness, with its guide where one is set."""
    if problem.config.estimation.guide == "fitness" or continuous_inputs(problem) is None:
        return evaluate
    return guided_fitness(problem, engine, recordings)


def _as_rows(genome: np.ndarray | None) -> np.ndarray | None:
    return None if genome is None else np.atleast_2d(genome)


def estimate(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    rng: np.random.Generator,
    seed_genome: np.ndarray | None = None,
    report: Callable[[int, float], None] = lambda g, f: None,
    carried: np.ndarray | None = None,
    from_model: bool = False,
) -> SearchResult:
    """Search simulator modifications that reproduce every recording (SPEC §7).

    Each candidate runs every tried controller for only ``header`` steps: nothing later
    enters the rolling mean metric. ``[estimation] optimizer`` picks the search:
    ``multistart`` (`eea.search.multistart`: hypotheses carried from the previous pass's
    final population and a fresh restart, 1.5 times the GA's evaluations) or ``ga`` (the
    paper: random genomes plus one copy of the previous best).

    With ``[[estimation.trial_parameters]]`` every candidate is scored by its profile over
    each trial's values (`estimation_fitness`) and the search's best gets its fitted values.

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        recordings: the target trials so far (c of them).
        rng: the phase's generator.
        seed_genome: (p,) the previous pass's best, placed once in the initial population.
        report: called with (generation, best fitness) after each generation.
        carried: (pop, p) the previous pass's final population (``multistart``), or None.
        from_model: instead of ``optimizer``, the multistart budget spent by the sparse
            candidate alone from the model as it is (`eea.search.sparse.sparse_search`:
            the misfit check's restart for a truth that is mostly the model).

    Returns:
        The best estimation genome (p,) and its rolling mean fitness (and each trial's
        fitted values, ``trial_values``, with trial parameters).
    """
    trials, c = problem.trials, len(recordings)
    found = _search(problem, engine, recordings, rng, seed_genome, report, carried, from_model)
    if trials is None:
        return found
    per_fit = trials.levels * len(trials.parameters)  # evaluations of one fit of one genome
    values = fit_trial_values(problem, engine, recordings, found.genome[None])[0]
    rollouts = (found.rollouts + c) * per_fit  # the search's, then the best's own fit
    return replace(found, rollouts=rollouts, trial_values=values[0])


def _search(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    rng: np.random.Generator,
    seed_genome: np.ndarray | None,
    report: Callable[[int, float], None],
    carried: np.ndarray | None,
    from_model: bool = False,
) -> SearchResult:
    """`estimate`'s search."""
    config, space = problem.config, problem.space
    est = config.estimation
    c = len(recordings)
    evaluate = estimation_fitness(problem, engine, recordings)
    if est.optimizer == "ga" and not from_model:
        ga = GeneticAlgorithm(
            config.ga, space.n_genes, est.population, est.generations, rng, seeds=seed_genome
        )
        return run_search(ga, evaluate, c, report)
    # multistart: the hypotheses come from the last pass's final population
    budget = int(evaluations_per_pass(est.population, est.generations, config.ga) * BUDGET_FACTOR)
    start = carried if carried is not None else _as_rows(seed_genome)
    searched = _searched(problem, engine, recordings, evaluate)
    sparse = est.optimizer == "multistart_sparse"
    if from_model:
        found = sparse_search(searched, space, budget, est.population, rng)
    else:
        found = multistart_search(
            searched, space, budget, est.population, rng, start, report, sparse=sparse
        )
    genomes, fitness, evaluations, unstable = found
    return SearchResult(
        genomes[0].copy(),
        float(fitness[0]),
        evaluations,
        evaluations * c,
        unstable,
        genomes,
        fitness,
    )
