"""The alternatives the estimation-exploration algorithm is measured against (no I/O).

Each baseline is run on a run's seed (with generators of its own, distinct from the
EEA's) against the same target, and reports the target trials it spent and the target
distance it reached:

* ``no_estimation``: exploration in the default simulator only, every controller
  transferred (the failure the paper starts from);
* ``target_evolution``: the same GA with every evaluation a target trial (the paper's
  "thousands of trials"), stopped once it matches the EEA's final target distance or at
  its budget;
* ``noise_injection`` (Jakobi 1997): exploration fitness averaged over K simulators drawn
  from the estimation prior (masses +0..max kg, lags 0..max), then transferred;
* ``random_prior``: exploration in one simulator drawn from that prior, then transferred;
* ``domain_randomisation``: what a practitioner does instead, at equal target trials: N
  controllers, each evolved for its mean distance over K simulators of its own drawn from
  the prior (the first is ``noise_injection``'s), each tried once on the target; its best
  after n trials is the best of the first n;
* ``oracle`` (simulated targets only): N explorations in the hidden truth itself, each
  tried on the target: the ceiling of what the exploration could deliver with a perfect
  simulator.

``no_estimation`` (``no_estimation_trials`` controllers), ``domain_randomisation`` and
``oracle`` (``[baselines] best_of`` each) are best-of-N baselines: after n trials each has
the farthest of its first n target distances, the EEA its champion after n passes. A
target trial that fell (`eea.robot.health`) counts as no walk: NaN among the target
distances, never the best of N.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from eea.config import BaselineSettings
from eea.cycle.exploration import explore
from eea.cycle.hedge import prior_simulators
from eea.cycle.metrics import fallen_score, forward_distance
from eea.cycle.problem import Problem
from eea.cycle.trial import Target
from eea.robot.model import Robot
from eea.robot.simparams import SimParams
from eea.rollout import Engine
from eea.search.base import pass_rng
from eea.search.ga import GeneticAlgorithm

# Pass indices of the baselines' generators: above the EEA's 1..passes, which the
# configuration caps at 9,999 ([run] passes), so the streams never collide.
# Domain randomisation's controller k uses _NOISE + k (k = 0 is noise injection's), the
# oracle's _ORACLE + k; best_of is capped at 1000, so no two streams collide.
_NO_ESTIMATION, _TARGET_EVOLUTION, _NOISE, _PRIOR = 10_000, 20_000, 30_000, 40_000
_ORACLE = 50_000

BASELINE_NAMES = (
    "no_estimation",
    "target_evolution",
    "noise_injection",
    "random_prior",
    "domain_randomisation",
    "oracle",
)
"""Every baseline, in the report's order (``oracle`` only against a simulated target)."""


def _so_far(
    have: dict[str, Any] | None, target: Target, reused: int = 0
) -> tuple[list[float], list[float]]:
    """A best-of-N baseline's distances so far, the target moved past their trials.

    Controller k of a best-of-N baseline depends on the seed and k alone, and is its
    target's next trial, so a baseline extended from n to N controllers is the one that
    asked for N from the start (on a noisy target too: its noise is drawn per trial index).
    ``reused``: the first controllers whose trial was made elsewhere (not on ``target``).
    """
    if have is None:
        return [], []
    target.trials += have["trials"] - reused
    return list(have["sim_distances"]), list(have["target_distances"])


def no_estimation(
    problem: Problem, engine: Engine, target: Target, have: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Evolve in the default simulator, transfer each controller.

    ``have``: this baseline's result with fewer controllers, extended (None: from none).
    """
    config, robot, settings = problem.config, problem.robot, problem.config.baselines
    sim, real = _so_far(have, target)
    for k in range(len(real), settings.no_estimation_trials):
        rng = pass_rng(config.run.seed, _NO_ESTIMATION + k, 0)
        default = SimParams.default(robot, fields=problem.space.fields)
        found = explore(problem, engine, default, rng)
        sim.append(found.fitness)
        real.append(target.trial(found.genome, config.exploration.steps).walked)
    return {"trials": len(real), "sim_distances": sim, "target_distances": real}


def target_evolution(problem: Problem, target: Target, goal: float) -> dict[str, Any]:
    """The GA with every evaluation on the target, until it walks ``goal`` metres.

    Its ``curve`` holds (target trials spent, best distance so far) after every trial of
    the first generation and after every later generation.
    """
    config, robot, settings = problem.config, problem.robot, problem.config.baselines
    exp = config.exploration
    rng = pass_rng(config.run.seed, _TARGET_EVOLUTION, 0)
    ga = GeneticAlgorithm(
        config.ga, robot.shape.weights, exp.population, settings.target_generations, rng
    )
    curve: list[tuple[int, float]] = []
    reached = False
    best = -np.inf
    while not ga.done and not reached:
        first = ga.generation == 1
        genomes = ga.ask()
        fitness = []
        for genome in genomes:
            trial = target.trial(genome, exp.steps)
            distance = trial.walked  # NaN for a fall, which scores below every walk
            fitness.append(
                distance if trial.fell < 0 else fallen_score([[trial.fell]], exp.steps)[0]
            )
            best = max(best, distance) if trial.fell < 0 else best
            if first:  # trial by trial through the first generation
                curve.append((target.trials, best))
            if distance >= goal:
                reached = True
                break
        record_fitness = np.full(len(genomes), -np.inf)
        record_fitness[: len(fitness)] = fitness
        record = ga.tell(record_fitness)
        if not first:
            curve.append((target.trials, record.best_fitness))
    return {
        "trials": target.trials,
        "goal": goal,
        "reached": reached,
        "best_target_distance": ga.best_fitness,
        "curve": curve,
    }


def _randomised(problem: Problem, engine: Engine, stream: int) -> tuple[np.ndarray, float]:
    """A controller evolved for its mean distance over K prior simulators of its own."""
    config, robot = problem.config, problem.robot
    k = config.baselines.noise_simulators
    sims = prior_simulators(problem.space, pass_rng(config.run.seed, stream, 1), k)
    exp = config.exploration
    ga = GeneticAlgorithm(
        config.ga,
        robot.shape.weights,
        exp.population,
        exp.generations,
        pass_rng(config.run.seed, stream, 0),
    )
    while not ga.done:
        genomes = ga.ask()
        n = len(genomes)
        result = engine.rollout(robot, sims.tile(n), np.repeat(genomes, k, axis=0), exp.steps)
        distance = forward_distance(result.com, robot.forward).reshape(n, k)
        fell = result.fell.reshape(n, k)
        score = np.where((fell >= 0).any(axis=1), fallen_score(fell, exp.steps), distance.mean(1))
        bad = result.unstable.reshape(n, k).any(axis=1)
        ga.tell(np.where(bad, -np.inf, score))
    return ga.best_genome, float(ga.best_fitness)


def randomised_controller(problem: Problem, engine: Engine, k: int) -> tuple[np.ndarray, float]:
    """Domain randomisation's controller k (k = 0: noise injection's) and its mean distance.

    Returns:
        ((weights,) the controller, its mean distance over its K prior simulators (m)).
    """
    return _randomised(problem, engine, _NOISE + k)


def noise_injection(problem: Problem, engine: Engine, target: Target) -> dict[str, Any]:
    """Evolve for the mean distance over K prior simulators, transfer the best."""
    genome, sim = _randomised(problem, engine, _NOISE)
    real = target.trial(genome, problem.config.exploration.steps).walked
    k = problem.config.baselines.noise_simulators
    return {"trials": 1, "sim_distance": sim, "target_distance": real, "simulators": k}


def domain_randomisation(
    problem: Problem,
    engine: Engine,
    target: Target,
    first: dict[str, Any] | None = None,
    have: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Best of N: N controllers each evolved over K prior simulators, each tried once.

    Args:
        problem: the run's configuration on its robot.
        engine: the engine.
        target: a fresh target.
        first: noise injection's result, which is controller 0 (None: run it here).
        have: this baseline's result with fewer controllers, extended (None: from none).

    Returns:
        ``trials`` (N), ``sim_distances`` and ``target_distances`` (N,) in order,
        ``simulators`` (K).
    """
    settings, steps = problem.config.baselines, problem.config.exploration.steps
    sim, real = _so_far(have, target, int(first is not None))
    for k in range(len(real), settings.best_of):
        if k == 0 and first is not None:
            sim.append(first["sim_distance"])
            real.append(first["target_distance"])
            continue
        genome, distance = _randomised(problem, engine, _NOISE + k)
        sim.append(distance)
        real.append(target.trial(genome, steps).walked)
    return {
        "trials": len(real),
        "sim_distances": sim,
        "target_distances": real,
        "simulators": settings.noise_simulators,
    }


def oracle(
    problem: Problem,
    engine: Engine,
    truth: SimParams,
    target: Target,
    have: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Best of N explorations in the hidden truth itself, each tried once on the target.

    ``have``: this baseline's result with fewer explorations, extended (None: from none).
    """
    config = problem.config
    sim, real = _so_far(have, target)
    for k in range(len(real), config.baselines.best_of):
        found = explore(problem, engine, truth, pass_rng(config.run.seed, _ORACLE + k, 0))
        sim.append(found.fitness)
        real.append(target.trial(found.genome, config.exploration.steps).walked)
    return {"trials": len(real), "sim_distances": sim, "target_distances": real}


def best_so_far(distances: list[float], n: int) -> np.ndarray:
    """(n,) the farthest of the first 1..n distances (NaN past the ones there are).

    A trial that fell walked nowhere (NaN): the best so far skips it, and is NaN only while
    every trial so far fell.
    """
    d = np.full(n, np.nan)
    have = np.fmax.accumulate(np.asarray(distances, dtype=np.float64)[:n])
    d[: len(have)] = have
    return d


def random_prior(problem: Problem, engine: Engine, target: Target) -> dict[str, Any]:
    """Evolve in one simulator drawn from the prior, transfer the best."""
    config = problem.config
    sim = prior_simulators(problem.space, pass_rng(config.run.seed, _PRIOR, 1), 1)
    found = explore(problem, engine, sim, pass_rng(config.run.seed, _PRIOR, 0))
    real = target.trial(found.genome, config.exploration.steps).walked
    return {
        "trials": 1,
        "sim_distance": found.fitness,
        "target_distance": real,
        "masses": sim.values[0, sim.mass_columns()].tolist(),
        "values": sim.values[0].tolist(),
        "lags": sim.lags[0].tolist(),
    }


def best_of_sizes(settings: BaselineSettings) -> dict[str, int]:
    """The controllers ``[baselines]`` asks of each best-of-N baseline."""
    return {
        "no_estimation": settings.no_estimation_trials,
        "domain_randomisation": settings.best_of,
        "oracle": settings.best_of,
    }


def _stale(done: dict[str, Any], settings: BaselineSettings, goal: float | None) -> set[str]:
    """The baselines in ``done`` that ``settings`` and ``goal`` ask to be run again.

    A best-of-N baseline with fewer controllers than asked (it is extended), and evolution
    on the target made for another goal (the EEA's final distance, which an extended run
    changes). A result without the count or goal (an earlier eea's) is kept.
    """
    stale = {k for k, n in best_of_sizes(settings).items() if done.get(k, {}).get("trials", n) < n}
    made_for = done.get("target_evolution", {}).get("goal", goal)
    if goal is not None and made_for != goal:
        stale.add("target_evolution")
    return stale


def baselines_complete(
    done: dict[str, Any] | None,
    settings: BaselineSettings,
    truth: bool,
    goal: float | None = None,
) -> bool:
    """Whether ``done`` holds every baseline as ``settings`` asks for it.

    Args:
        done: a run's baselines (None: none yet).
        settings: the ``[baselines]`` they are wanted with.
        truth: whether the target is simulated (only then is there an oracle).
        goal: the run's final target distance (None: not checked).
    """
    if done is None:
        return False
    names = [n for n in BASELINE_NAMES if truth or n != "oracle"]
    return all(n in done for n in names) and not _stale(done, settings, goal)


def run_baselines(
    problem: Problem,
    engine: Engine,
    make_target: Callable[[], Target],
    goal: float,
    truth: SimParams | None = None,
    done: dict[str, Any] | None = None,
    truth_robot: Robot | None = None,
) -> dict[str, Any]:
    """Every baseline for one run; ``make_target()`` gives a fresh target (trials from 0).

    Args:
        problem: the run's configuration on its robot (its seed drives the baselines'
            generators, its ``[baselines]`` their sizes).
        engine: the engine.
        make_target: a function returning a new target.
        goal: the EEA's final target distance in this run (target evolution stops there).
        truth: the hidden target as a simulator (batch 1), for the oracle; None (a real
            robot) leaves the oracle out.
        done: baselines already computed for this run (a baselines.json written by an
            earlier eea, or with fewer trials): kept as they are, only the missing ones are
            run, a best-of-N baseline with fewer controllers than the configuration asks
            for is extended (its first ones stay as they are), and evolution on the target
            made for another goal is run again.
        truth_robot: the robot the target is, where it differs from ``problem.robot`` in
            ways no unknown says (`eea.robot.reality`): the oracle explores in it.

    Returns:
        ``{name: result}``, plain JSON-ready values.
    """
    out = dict(done or {})
    short = {k: out.pop(k) for k in _stale(out, problem.config.baselines, goal) if k in out}
    if "no_estimation" not in out:
        out["no_estimation"] = no_estimation(
            problem, engine, make_target(), short.get("no_estimation")
        )
    if "target_evolution" not in out:
        out["target_evolution"] = target_evolution(problem, make_target(), goal)
    if "noise_injection" not in out:
        out["noise_injection"] = noise_injection(problem, engine, make_target())
    if "random_prior" not in out:
        out["random_prior"] = random_prior(problem, engine, make_target())
    if "domain_randomisation" not in out:
        out["domain_randomisation"] = domain_randomisation(
            problem,
            engine,
            make_target(),
            out["noise_injection"],
            short.get("domain_randomisation"),
        )
    if truth is not None and "oracle" not in out:
        real = problem if truth_robot is None else dataclasses.replace(problem, robot=truth_robot)
        out["oracle"] = oracle(real, engine, truth, make_target(), short.get("oracle"))
    ordered = {k: out[k] for k in BASELINE_NAMES if k in out}  # as a whole run writes them
    return ordered | {k: v for k, v in out.items() if k not in ordered}
