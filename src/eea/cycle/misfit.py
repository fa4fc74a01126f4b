"""Whether a misfit is the search's or the model's (``[estimation] misfit_check``).

Why (docs/results/measurements §6, sparse targets; issue "Robots that differ in ways nobody
declared"): an estimate that fits the trials worse than the target fits itself is either a
search that has not found what is there (a trapped search: on a simulated target drawn
from the prior the truth reproduces every trial exactly) or a model no declared unknown can
make reproduce the trials (a wrong model: undeclared physics). `estimate_status` alone
calls both ``misfit``. With ``misfit_check = "restarts"`` a suspected misfit gets
`RESTARTS` more searches of the same recordings, each from scratch (none of the carried
hypotheses, a generator of its own, the pass's budget each: `restart`), and the verdict
comes from how their best fits agree (`verdict`):

* one of them fits within ``tolerance`` of the bound: the first search had failed; the
  estimate is the best search's and the status as `estimate_status` judges it;
* the two best fits agree (their difference at most `AGREE` of what the best still lacks
  of the bound): independent searches reach the same shortfall, so no declared simulator
  does better: ``misfit`` (a wrong model);
* otherwise ``unconverged``: the searches disagree, so the shortfall may be the search's.

The estimate kept is the best search's, its final population merged with the others' (best
first), so a resumed run carries exactly what the uninterrupted one did.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.cycle.estimation import STATUS_TOLERANCE, estimate, estimate_status
from eea.cycle.problem import Problem
from eea.cycle.trial import Recording
from eea.rollout import Engine
from eea.search.base import MISFIT, SearchResult, pass_rng

RESTARTS = 2
"""Searches from scratch a suspected misfit gets, beside the pass's own."""
AGREE = 0.25
"""The two best fits agree where they differ by at most this share of the best's shortfall."""
RESTART_SEARCHES = ("model", "multistart")
"""What the restarts search with, in turn (`restart`): first the sparse candidate alone
from the model as it is, with the whole budget (`eea.search.sparse.sparse_search`: the
plain search's trap on the bounds leaves every plain search a few tenths of a kilogram off
on every body, alike, so they would agree; inside a multistart pass the candidate's fifth
of the budget frees one unknown, and a truth with a second one, or one near the top of
its range, failed alike in every restart: docs/results/measurements §10; its first stage
tries pairs of unknowns too, since a stand-in fits better than either of two true ones
alone), then the plain
multistart search (two sparse searches start from the same model and end alike too)."""
SUSPECT_STATUSES = ("misfit",)
"""The `estimate_status` values the check looks into."""


@dataclass(frozen=True)
class MisfitVerdict:
    """The outcome of the check of one pass.

    Attributes:
        status: ``ok``, ``ambiguous``, ``misfit`` or ``unconverged``.
        estimation: the estimation kept (the best search's, populations merged).
        searches: (1 + RESTARTS,) each search's best fitness, the pass's own first, then
            the restarts in order (empty: not checked).
    """

    status: str
    estimation: SearchResult
    searches: tuple[float, ...] = ()


def bound(repeat: float) -> float:
    """What the best declared simulator can fit: the target's repeat fitness, else 1.

    A noise-free simulated target is reproduced exactly by its truth (fitness 1); a noisy
    one bounds the fit by how well it repeats itself (`repeat_fitness`, measured by
    ``[trial] retests``; NaN: not measured).
    """
    return float(repeat) if np.isfinite(repeat) else 1.0


def verdict(fitness: np.ndarray, ceiling: float, tolerance: float) -> str:
    """Whether searches' best fits say a failed search or a wrong model.

    Args:
        fitness: (s,) each search's best fitness, s >= 2.
        ceiling: the best fit a declared simulator can have (`bound`).
        tolerance: the shortfall that counts as fitting (`STATUS_TOLERANCE`).

    Returns:
        ``"fits"`` (the best is within ``tolerance`` of ``ceiling``), ``"misfit"`` (the two
        best agree within `AGREE` of the best's shortfall) or ``"unconverged"``.
    """
    f = np.sort(np.asarray(fitness, dtype=np.float64))[::-1]
    short = ceiling - f[0]
    if short <= tolerance:
        return "fits"
    return "misfit" if f[0] - f[1] <= AGREE * short else "unconverged"


def merged(results: list[SearchResult]) -> SearchResult:
    """The best search's result, with every search's final population, best first.

    Args:
        results: the searches of one pass's recordings (the pass's own first).

    Returns:
        The best result (the first of equals) with the populations concatenated and ranked
        by fitness (stable: ties keep the searches' order), and the evaluations, rollouts
        and unstable counts of all.
    """
    best = max(range(len(results)), key=lambda i: (results[i].fitness, -i))
    order = [best, *(i for i in range(len(results)) if i != best)]
    g = np.concatenate([np.atleast_2d(results[i].population) for i in order])
    f = np.concatenate([np.asarray(results[i].population_fitness, float) for i in order])
    rank = np.argsort(-np.where(np.isfinite(f), f, -np.inf), kind="stable")
    head = results[best]
    rank = rank[: len(np.atleast_2d(head.population))]  # the population's size stays
    return SearchResult(
        head.genome,
        head.fitness,
        sum(r.evaluations for r in results),
        sum(r.rollouts for r in results),
        sum(r.unstable for r in results),
        g[rank],
        f[rank],
        head.trial_values,
    )


def restart(
    problem: Problem, engine: Engine, recordings: list[Recording], k: int, rng: np.random.Generator
) -> SearchResult:
    """Restart ``k`` of a suspected misfit: `RESTART_SEARCHES`'s ``k``-th, from scratch.

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        recordings: the trials the pass's estimation fitted.
        k: which restart (0-based).
        rng: its generator.
    """
    if RESTART_SEARCHES[k % len(RESTART_SEARCHES)] == "model":
        return estimate(problem, engine, recordings, rng, from_model=True)
    if problem.config.estimation.optimizer != "multistart":
        config = problem.config.replace("estimation", optimizer="multistart")
        problem = dataclasses.replace(problem, config=config)
    return estimate(problem, engine, recordings, rng)


def suspected(fitness: float, status: str, ceiling: float) -> bool:
    """Whether a pass's estimate gets the check: called a misfit, or short of the bound.

    The second catches an estimate stuck from pass 1, which `estimate_status` (comparing
    with earlier passes) calls ``ok``.
    """
    return status in SUSPECT_STATUSES or fitness < ceiling - STATUS_TOLERANCE


def check_misfit(
    problem: Problem,
    engine: Engine,
    recordings: list[Recording],
    estimated: SearchResult,
    status: str,
    best_before: float,
    repeat: float,
    pass_index: int,
    report: Callable[[int, float], None] = lambda g, f: None,
) -> MisfitVerdict:
    """The check of one pass's estimate (``[estimation] misfit_check = "restarts"``).

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        recordings: the trials the pass's estimation fitted.
        estimated: that estimation.
        status: its `estimate_status`.
        best_before: the best estimation fitness of the earlier passes (as for the status).
        repeat: the target's repeat fitness so far (NaN: not measured).
        pass_index: the pass (the restarts' generators).
        report: called with (restart, best fitness) after each restart.

    Returns:
        The verdict; where the estimate is not suspected (`suspected`), its own status and
        estimation unchanged, with no restarts.
    """
    ceiling = bound(repeat)
    if not suspected(estimated.fitness, status, ceiling):
        return MisfitVerdict(status, estimated)
    seed = problem.config.run.seed
    restarts = []
    for k in range(RESTARTS):
        rng = pass_rng(seed, pass_index, MISFIT, k)
        restarts.append(restart(problem, engine, recordings, k, rng))
        report(k + 1, max(estimated.fitness, *(r.fitness for r in restarts)))
    kept = merged([estimated, *restarts])
    fits = [estimated.fitness, *(r.fitness for r in restarts)]
    said = verdict(np.array(fits), ceiling, STATUS_TOLERANCE)
    if said == "fits":
        est = problem.config.estimation
        said = estimate_status(
            problem.space, kept, best_before, consistent=est.uncertainty_tolerance, repeat=repeat
        )
    return MisfitVerdict(said, kept, tuple(float(f) for f in fits))
