"""Exploration (SPEC §5, §12): a controller that walks far in a simulator or an ensemble.

Also its predicted distance, and one pass's exploration wired from what the estimation
knows (`explore_pass`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.cycle.ensemble import EnsembleSpec, aggregate, member_source
from eea.cycle.metrics import fallen_score, forward_distance
from eea.cycle.problem import Problem
from eea.robot.simparams import SimParams
from eea.rollout import Engine, RolloutResult
from eea.search.base import ENSEMBLE, EXPLORATION, PREDICTION, SearchResult, pass_rng, run_search
from eea.search.ga import GeneticAlgorithm

Members = Callable[[], SimParams]
"""Gives the K simulators of an ensemble for the next generation (`eea.cycle.ensemble`)."""


def explore(
    problem: Problem,
    engine: Engine,
    simulator: SimParams,
    rng: np.random.Generator,
    report: Callable[[int, float], None] = lambda g, f: None,
    members: Members | None = None,
    size: int | None = None,
    how: str | None = None,
    seeds: np.ndarray | None = None,
) -> SearchResult:
    """Evolve a controller that walks far in one simulator or an ensemble (SPEC §5).

    With an ensemble, each generation's genomes are run in all K members in one batched
    engine call (genome-major: genome i's K rollouts are contiguous) and the K distances
    are aggregated as ``[exploration] aggregate`` says; a genome whose rollout went
    unstable in any member gets the worst fitness, and one that falls in any member
    (`eea.robot.health`) scores below every genome that falls in none (`fallen_score`).

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        simulator: the simulator to explore in, batch 1 (used where ``members`` is None).
        rng: the phase's generator.
        report: called with (generation, best fitness) after each generation.
        members: gives the ensemble for each generation; None: ``simulator`` alone.
        size: the members' number K (None: ``[exploration] ensemble``).
        how: how the K distances become one fitness (None: ``[exploration] aggregate``).
        seeds: (s, weights) controllers that replace the first s random genomes of the
            initial population (after a change: the champion, docs/spec.md §15); None:
            all random.

    Returns:
        The best controller genome (weights,) and its fitness (m): its forward distance in the
        simulator, or its aggregate over the ensemble.
    """
    config, robot = problem.config, problem.robot
    exp = config.exploration
    ga = GeneticAlgorithm(
        config.ga, robot.shape.weights, exp.population, exp.generations, rng, seeds=seeds
    )
    draw = members if members is not None else (lambda: simulator)
    k = (exp.ensemble if size is None else size) if members is not None else 1
    how = exp.aggregate if how is None else how

    def evaluate(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sims = draw()
        n = len(genomes)
        result = engine.rollout(robot, sims.tile(n), np.repeat(genomes, k, axis=0), exp.steps)
        distance = forward_distance(result.com, robot.forward).reshape(n, k)
        fell = result.fell.reshape(n, k)
        walked = distance[:, 0] if k == 1 else aggregate(distance, how, exp.cvar_fraction)
        score = np.where((fell >= 0).any(axis=1), fallen_score(fell, exp.steps), walked)
        return score, result.unstable.reshape(n, k).any(axis=1)

    return run_search(ga, evaluate, k, report)


def predict(
    problem: Problem, engine: Engine, controller: np.ndarray, members: Members
) -> tuple[float, float]:
    """The ensemble's prediction of a controller's distance: mean and SD (ddof 0), m.

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        controller: (weights,) the controller.
        members: gives the K simulators to predict with: a fresh draw from its own
            generator for a noisy ensemble, not the draws the controller was selected on
            (a noiseless ``estimation`` ensemble has only its fixed members).
    """
    sims, robot, steps = members(), problem.robot, problem.config.exploration.steps
    result = engine.rollout(robot, sims, np.repeat(controller[None], len(sims), axis=0), steps)
    d = forward_distance(result.com, robot.forward)
    return float(d.mean()), float(d.std())


def ensemble_members(
    spec: EnsembleSpec,
    simulator: SimParams,
    candidates: SimParams | None,
    rng: np.random.Generator,
    knowledge: tuple | None = None,
) -> Members | None:
    """The ensemble's member source, or None for the paper's single simulator.

    ``knowledge`` (the space, the estimate's values and spreads) feeds the
    ``uncertainty`` source (`eea.cycle.ensemble.member_source`).
    """
    if spec.size == 1:
        return None
    return member_source(spec, simulator, candidates, rng, knowledge)


@dataclass(frozen=True)
class PassExploration:
    """One pass's exploration, up to the controller tried on the target.

    Attributes:
        simulator: the simulator explored in (batch 1): the default in pass 1, else the
            last estimate.
        candidates: the last estimation's best distinct simulators, None in pass 1.
        search: the exploration's outcome (population best first; the best is tried).
        sim: the tried controller's rollout in ``simulator`` alone (batch 1).
        predicted: its predicted distance (m): in ``simulator`` for an ensemble of 1,
            else the ensemble's mean over a fresh draw (`predict`).
        predicted_sd: the SD of that prediction over the members (m); 0 for 1 member.
    """

    simulator: SimParams
    candidates: SimParams | None
    search: SearchResult
    sim: RolloutResult
    predicted: float
    predicted_sd: float

    @property
    def controller(self) -> np.ndarray:
        """(weights,) the controller to try on the target."""
        return self.search.population[0]


def explore_pass(
    problem: Problem,
    engine: Engine,
    p: int,
    estimate: np.ndarray | None,
    top: np.ndarray | None,
    spreads: np.ndarray | None,
    report: Callable[[int, float], None] = lambda g, f: None,
    plain: bool = False,
    seeds: np.ndarray | None = None,
) -> PassExploration:
    """Pass ``p``'s exploration from what the estimation knew after pass ``p - 1``.

    The cycle's own wiring (`eea.cycle.algorithm.run_cycle`): the simulator, the
    ensemble's members (``[exploration] ensemble``, ``ensemble_source``), the search, the
    controller to try and its prediction, each from the pass's own generator of
    ``[run] seed``; so a finished run's pass can be explored again exactly as it was, or
    with other exploration settings.

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        p: the pass, from 1.
        estimate: (genes,) the last estimate's genome; None before the first estimation.
        top: (k, genes) the last estimation's best distinct genomes, or None.
        spreads: (genes,) the last estimate's per-gene spreads, or None.
        report: called with (generation, best fitness) after each generation.
        plain: explore in ``simulator`` alone whatever ``[exploration] ensemble`` says
            (the estimate is trusted: ``trust_misfit``); the prediction is then the
            controller's distance there.
        seeds: (s, weights) controllers the search starts from beside random ones
            (`explore`); None: all random.
    """
    config, robot, space, spec = problem.config, problem.robot, problem.space, problem.ensemble
    seed = config.run.seed
    if estimate is None:
        simulator = SimParams.default(robot, fields=space.fields)
    else:
        simulator = space.simulators(estimate)
    candidates = None if top is None else space.simulators(top)
    values = None if estimate is None else space.decode(estimate)[0]
    knowledge = (space, values, spreads)
    members = None
    if not plain:
        members = ensemble_members(
            spec, simulator, candidates, pass_rng(seed, p, ENSEMBLE), knowledge
        )
    rng = pass_rng(seed, p, EXPLORATION)
    search = explore(problem, engine, simulator, rng, report, members, seeds=seeds)
    controller = search.population[0]
    twin = engine.rollout(robot, simulator, controller[None], config.exploration.steps)
    if members is None:
        predicted = float(forward_distance(twin.com[0], robot.forward)), 0.0
    else:
        draw = member_source(spec, simulator, candidates, pass_rng(seed, p, PREDICTION), knowledge)
        predicted = predict(problem, engine, controller, draw)
    return PassExploration(simulator, candidates, search, twin, *predicted)
