"""The hedge (docs/spec.md §17): where the estimate misfits, the trials choose the simulator.

A controller explored in an estimate that no declared simulator makes fit the trials may
walk worse on the target than one explored in the unchanged model, or over the prior
(domain randomisation): a wrong model explained by wrong masses. With ``[exploration]
hedge = "sources"``, a pass after a confirmed ``misfit`` (``[estimation] misfit_check``)
explores in one of three *sources*, chosen by what the earlier trials of each walked on
the target:

* ``estimate``: the cycle's own exploration (the estimate, its ensemble);
* ``randomised``: over K simulators drawn uniformly from the estimation prior (``[baselines]
  noise_simulators``, the mean distance: the domain randomisation baseline's recipe);
* ``model``: in the unchanged model alone (the no-estimation baseline's recipe).

A source not tried yet is tried first (in that order); then the one whose trials walked
farthest on average (a fall counts as 0 m). A pass whose estimate is not a misfit explores
in the estimate. The champion stays the controller that walked farthest on the target,
whichever source it came from. Pure functions; the cycle wires them
(`eea.cycle.algorithm`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from eea.cycle.exploration import PassExploration, explore, explore_pass, predict
from eea.cycle.problem import Problem
from eea.robot.simparams import EstimationSpace, SimParams
from eea.rollout import Engine
from eea.search.base import EXPLORATION, HEDGE, pass_rng

SOURCES = ("estimate", "randomised", "model")
"""Where a hedged pass explores, in the order untried sources are tried."""

HEDGED = {
    "estimate": "estimate",
    "randomised": "prior (domain randomisation)",
    "model": "unchanged model",
}
"""Each source in words (the status line, the report)."""

History = tuple[tuple[str, float], ...]
"""Each pass's source and its first trial's walk on the target (m; NaN: it fell)."""


def prior_simulators(space: EstimationSpace, rng: np.random.Generator, n: int) -> SimParams:
    """``n`` simulators drawn uniformly from the estimation prior (its genes uniform)."""
    return space.simulators(rng.uniform(-1.0, 1.0, (n, space.n_genes)))


def source_scores(history: History) -> dict[str, float]:
    """Each tried source's mean walk over its trials (m; a fall counts as 0 m).

    Args:
        history: each pass's source and walk, pass 1 first.

    Returns:
        The tried sources' scores, in `SOURCES` order.
    """
    walks: dict[str, list[float]] = {s: [] for s in SOURCES}
    for source, walked in history:
        walks[source].append(walked if math.isfinite(walked) else 0.0)
    return {s: float(np.mean(w)) for s, w in walks.items() if w}


def choose_source(history: History, misfit: bool) -> str:
    """The source the next pass explores in.

    Args:
        history: each earlier pass's source and walk on the target.
        misfit: whether the last estimate is a confirmed misfit.

    Returns:
        ``estimate`` where the estimate is not a misfit; else an untried source (in
        `SOURCES` order), else the one whose trials walked farthest on average (ties: the
        earlier in `SOURCES`).
    """
    if not misfit:
        return "estimate"
    scores = source_scores(history)
    for source in SOURCES:
        if source not in scores:
            return source
    return max(SOURCES, key=lambda s: scores[s])  # max keeps the first of equals


def explore_source(
    problem: Problem,
    engine: Engine,
    p: int,
    source: str,
    report: Callable[[int, float], None] = lambda g, f: None,
) -> PassExploration:
    """Pass ``p``'s exploration in ``randomised`` or ``model`` (the unchanged model's robot).

    Both use the pass's exploration generator (a pass explores in one source only);
    ``randomised`` draws its K simulators from ``SeedSequence(seed, spawn_key=(p, 6))``.
    The pass's simulator is the model's default; the prediction is the controller's mean
    and SD over the K prior simulators (``randomised``) or its distance in the model.

    Args:
        problem: the configuration on the robot as declared (no additions).
        engine: the rollout engine.
        p: the pass, from 1.
        source: ``randomised`` or ``model``.
        report: called with (generation, best fitness) after each generation.
    """
    if source == "model":
        return explore_pass(problem, engine, p, None, None, None, report, plain=True)
    if source != "randomised":
        raise ValueError(f"source must be randomised or model here, got {source!r}")
    config, robot = problem.config, problem.robot
    seed, k = config.run.seed, config.baselines.noise_simulators
    prior = prior_simulators(problem.space, pass_rng(seed, p, HEDGE), k)
    default = SimParams.default(robot, fields=problem.space.fields)
    members = lambda: prior  # noqa: E731 (the same K members every generation)
    rng = pass_rng(seed, p, EXPLORATION)
    search = explore(problem, engine, default, rng, report, members, size=k, how="mean")
    controller = search.population[0]
    twin = engine.rollout(robot, default, controller[None], config.exploration.steps)
    predicted = predict(problem, engine, controller, members)
    return PassExploration(default, None, search, twin, *predicted)
