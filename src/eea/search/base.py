"""What both searches share: their outcome, their generators, the GA loop (SPEC §6).

Randomness: pass p's exploration, estimation, exploration ensemble and prediction
ensemble each draw from their own generator, ``SeedSequence(seed, spawn_key=(p, phase))``,
so results depend on the seed only (not on threads, batch sizes or how many passes were
asked for), and the paper's plain exploration draws exactly what it drew before
ensembles existed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.search.ga import GeneticAlgorithm

EXPLORATION, ESTIMATION, ENSEMBLE, PREDICTION, MISFIT, ADDITION, HEDGE = 0, 1, 2, 3, 4, 5, 6
"""The phases' indices in a pass's spawn key (MISFIT: the restarts of `eea.cycle.misfit`,
ADDITION: the estimations of `eea.cycle.additions`, each with one more key; HEDGE: the
prior simulators of a hedged pass, `eea.cycle.hedge`)."""

Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""(k, n_genes) genomes -> ((k,) fitness, (k,) unstable flags), one batched call."""

GuidedEvaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""(k, n_genes) genomes -> ((k,) fitness, (k,) unstable flags, (k,) guide): the guide is
what a local search climbs (another score of the same rollouts), the fitness what it
keeps (`eea.search.alternating.PassSearch`)."""


@dataclass(frozen=True)
class SearchResult:
    """The outcome of one GA pass.

    Attributes:
        genome: the best genome.
        fitness: its fitness.
        evaluations: genomes evaluated.
        rollouts: rollouts run (estimation runs one per tried controller per genome).
        unstable: evaluations whose physics went unstable (given the worst fitness).
        population: (pop, n_genes) the final population, best first.
        population_fitness: (pop,) its fitness.
        trial_values: (c, t) each trial's fitted trial parameters
            (`eea.cycle.trial_values`), or None where none are declared.
    """

    genome: np.ndarray
    fitness: float
    evaluations: int
    rollouts: int
    unstable: int
    population: np.ndarray
    population_fitness: np.ndarray
    trial_values: np.ndarray | None = None


def pass_rng(seed: int, pass_index: int, phase: int, *more: int) -> np.random.Generator:
    """The generator of one phase of one pass (``more``: a search within the phase)."""
    key = (pass_index, phase, *more)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def run_search(
    ga: GeneticAlgorithm,
    evaluate: Evaluate,
    rollouts_per_eval: int,
    report: Callable[[int, float], None],
) -> SearchResult:
    """Run a GA to its end on a batched fitness; count unstable evaluations."""
    unstable = 0
    while not ga.done:
        genomes = ga.ask()
        fitness, bad = evaluate(genomes)
        unstable += int(bad.sum())
        record = ga.tell(np.where(bad, -np.inf, fitness))
        report(record.generation, record.best_fitness)
    return SearchResult(
        ga.best_genome,
        ga.best_fitness,
        ga.evaluations,
        ga.evaluations * rollouts_per_eval,
        unstable,
        ga.genomes.copy(),
        ga.fitness.copy(),
    )
