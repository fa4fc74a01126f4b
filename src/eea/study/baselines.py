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
* ``random_prior``: exploration in one simulator drawn from that prior, then transferred.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from eea.cycle.exploration import explore
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.cycle.trial import Target
from eea.robot.simparams import EstimationSpace, SimParams
from eea.rollout import Engine
from eea.search.base import pass_rng
from eea.search.ga import GeneticAlgorithm

# Pass indices of the baselines' generators: above the EEA's 1..passes, which the
# configuration caps at 9,999 ([run] passes), so the streams never collide.
_NO_ESTIMATION, _TARGET_EVOLUTION, _NOISE, _PRIOR = 10_000, 20_000, 30_000, 40_000


def prior_simulators(space: EstimationSpace, rng: np.random.Generator, n: int) -> SimParams:
    """``n`` simulators drawn uniformly from the estimation prior (its genes uniform)."""
    return space.simulators(rng.uniform(-1.0, 1.0, (n, space.n_genes)))


def no_estimation(problem: Problem, engine: Engine, target: Target) -> dict[str, Any]:
    """Evolve in the default simulator, transfer each controller."""
    config, robot, settings = problem.config, problem.robot, problem.config.baselines
    sim, real = [], []
    for k in range(settings.no_estimation_trials):
        rng = pass_rng(config.run.seed, _NO_ESTIMATION + k, 0)
        default = SimParams.default(robot, fields=problem.space.fields)
        found = explore(problem, engine, default, rng)
        sim.append(found.fitness)
        real.append(target.trial(found.genome, config.exploration.steps).distance)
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
            distance = target.trial(genome, exp.steps).distance
            fitness.append(distance)
            best = max(best, distance)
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


def noise_injection(problem: Problem, engine: Engine, target: Target) -> dict[str, Any]:
    """Evolve for the mean distance over K prior simulators, transfer the best."""
    config, robot = problem.config, problem.robot
    k = config.baselines.noise_simulators
    sims = prior_simulators(problem.space, pass_rng(config.run.seed, _NOISE, 1), k)
    exp = config.exploration
    ga = GeneticAlgorithm(
        config.ga,
        robot.shape.weights,
        exp.population,
        exp.generations,
        pass_rng(config.run.seed, _NOISE, 0),
    )
    while not ga.done:
        genomes = ga.ask()
        n = len(genomes)
        result = engine.rollout(robot, sims.tile(n), np.repeat(genomes, k, axis=0), exp.steps)
        distance = forward_distance(result.com, robot.forward).reshape(n, k)
        bad = result.unstable.reshape(n, k).any(axis=1)
        ga.tell(np.where(bad, -np.inf, distance.mean(axis=1)))
    real = target.trial(ga.best_genome, exp.steps).distance
    return {"trials": 1, "sim_distance": ga.best_fitness, "target_distance": real, "simulators": k}


def random_prior(problem: Problem, engine: Engine, target: Target) -> dict[str, Any]:
    """Evolve in one simulator drawn from the prior, transfer the best."""
    config = problem.config
    sim = prior_simulators(problem.space, pass_rng(config.run.seed, _PRIOR, 1), 1)
    found = explore(problem, engine, sim, pass_rng(config.run.seed, _PRIOR, 0))
    real = target.trial(found.genome, config.exploration.steps).distance
    return {
        "trials": 1,
        "sim_distance": found.fitness,
        "target_distance": real,
        "masses": sim.values[0, sim.mass_columns()].tolist(),
        "values": sim.values[0].tolist(),
        "lags": sim.lags[0].tolist(),
    }


def run_baselines(
    problem: Problem, engine: Engine, make_target: Callable[[], Target], goal: float
) -> dict[str, Any]:
    """Every baseline for one run; ``make_target()`` gives a fresh target (trials from 0).

    Args:
        problem: the run's configuration on its robot (its seed drives the baselines'
            generators, its ``[baselines]`` their sizes).
        engine: the engine.
        make_target: a function returning a new target.
        goal: the EEA's final target distance in this run (target evolution stops there).

    Returns:
        ``{name: result}``, plain JSON-ready values.
    """
    return {
        "no_estimation": no_estimation(problem, engine, make_target()),
        "target_evolution": target_evolution(problem, make_target(), goal),
        "noise_injection": noise_injection(problem, engine, make_target()),
        "random_prior": random_prior(problem, engine, make_target()),
    }
