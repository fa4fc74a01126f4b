"""The paper's genetic algorithm (SPEC §6): pure operators and an ask/tell optimiser.

One generation: evaluate the genomes without a fitness; sort best first; keep the best
``survivor_fraction`` of the population unchanged (with their fitness); fill the rest with
children, each a copy of the winner of a ``tournament``-way tournament among the
survivors; mutate each child gene with probability ``mutation_rate`` (with probability
``nudge_probability`` by +-``nudge``, clipped to [-1, 1], otherwise replaced by a fresh
uniform value); pair ``crossover_fraction`` of the children into disjoint pairs and apply
one-point crossover to each pair. The initial population is generation 1, so a pass of
G generations costs ``population + (G - 1) * children`` evaluations.

The optimiser is generic in genome length and fitness: the caller evaluates what `ask`
returns and hands the fitness to `tell`. Higher fitness is better; NaN counts as the worst.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LOW, HIGH = -1.0, 1.0
"""Every gene lies in [LOW, HIGH]."""


@dataclass(frozen=True)
class GASettings:
    """Operator settings, shared by both phases (the ``[ga]`` section).

    Attributes:
        survivor_fraction: share of the population kept each generation (0.5).
        tournament: tournament size (3).
        mutation_rate: per-gene mutation probability (0.01).
        nudge: size of a nudge mutation (0.0001).
        nudge_probability: share of mutations that are nudges rather than replacements.
        crossover_fraction: share of the children paired for crossover (0.48: 24 of 50).
    """

    survivor_fraction: float = 0.5
    tournament: int = 3
    mutation_rate: float = 0.01
    nudge: float = 0.0001
    nudge_probability: float = 0.5
    crossover_fraction: float = 0.48


def _round(x: float) -> int:
    return int(math.floor(x + 0.5))


def brood_sizes(settings: GASettings, population: int) -> tuple[int, int, int]:
    """Whole numbers of (survivors, children, crossover pairs) for a population size.

    Raises:
        ValueError: if the population is too small for the settings.
    """
    survivors = _round(settings.survivor_fraction * population)
    children = population - survivors
    pairs = _round(settings.crossover_fraction * children)
    if survivors < settings.tournament or children < 1 or 2 * pairs > children:
        raise ValueError(
            f"population {population} is too small: it needs at least "
            f"{settings.tournament} survivors for the tournament and one child "
            f"(got {survivors} survivors, {children} children, {pairs} crossover pairs)"
        )
    return survivors, children, pairs


def rank(fitness: np.ndarray) -> np.ndarray:
    """Indices that sort fitness best first; ties keep their order, NaN sorts last.

    Args:
        fitness: (pop,) fitness values.

    Returns:
        (pop,) indices.
    """
    f = np.where(np.isnan(fitness), -np.inf, fitness)
    return np.argsort(-f, kind="stable")


def tournament_select(
    rng: np.random.Generator, fitness: np.ndarray, n: int, size: int
) -> np.ndarray:
    """Winners of ``n`` tournaments, each among ``size`` distinct contestants.

    Args:
        rng: the generator.
        fitness: (s,) fitness of the candidates (the survivors).
        n: number of tournaments.
        size: contestants per tournament, ``size <= s``.

    Returns:
        (n,) indices into ``fitness`` of the winners (the first best on ties).
    """
    s = fitness.shape[0]
    contestants = np.argsort(rng.random((n, s)), axis=1)[:, :size]  # (n, size), distinct
    f = np.where(np.isnan(fitness), -np.inf, fitness)[contestants]
    return contestants[np.arange(n), np.argmax(f, axis=1)]


def mutate(
    rng: np.random.Generator,
    genomes: np.ndarray,
    rate: float,
    nudge: float,
    nudge_probability: float = 0.5,
) -> np.ndarray:
    """Point mutations: each gene mutates with probability ``rate``.

    A mutated gene is nudged by ``+-nudge`` (sign at random, clipped to [-1, 1]) with
    probability ``nudge_probability``, otherwise replaced by a uniform value in [-1, 1].

    Args:
        rng: the generator.
        genomes: (k, n) genomes (not modified).
        rate: per-gene mutation probability.
        nudge: nudge size.
        nudge_probability: probability that a mutation is a nudge.

    Returns:
        (k, n) mutated copies.
    """
    shape = genomes.shape
    hit = rng.random(shape) < rate
    is_nudge = rng.random(shape) < nudge_probability
    sign = np.where(rng.random(shape) < 0.5, -1.0, 1.0)
    fresh = rng.uniform(LOW, HIGH, shape)
    nudged = np.clip(genomes + sign * nudge, LOW, HIGH)
    return np.where(hit, np.where(is_nudge, nudged, fresh), genomes)


def one_point_crossover(rng: np.random.Generator, genomes: np.ndarray, pairs: int) -> np.ndarray:
    """One-point crossover of ``pairs`` disjoint random pairs of genomes.

    For each pair a cut point c is drawn uniformly in 1..n-1 (between genes) and the
    genes from c on are swapped.

    Args:
        rng: the generator.
        genomes: (k, n) genomes (not modified), ``2 * pairs <= k``.
        pairs: number of pairs.

    Returns:
        (k, n) genomes after crossover.
    """
    k, n = genomes.shape
    out = genomes.copy()
    if pairs == 0 or n < 2:
        return out
    chosen = rng.permutation(k)[: 2 * pairs]
    a, b = chosen[:pairs], chosen[pairs:]
    cuts = rng.integers(1, n, size=pairs)  # in [1, n - 1]
    tail = np.arange(n)[None, :] >= cuts[:, None]  # (pairs, n)
    out[a] = np.where(tail, genomes[b], genomes[a])
    out[b] = np.where(tail, genomes[a], genomes[b])
    return out


@dataclass(frozen=True)
class GenerationRecord:
    """What one generation did (returned by `GeneticAlgorithm.tell`, never printed).

    Attributes:
        generation: its number, 1 for the initial population.
        best_fitness: the best fitness in the population after it.
        evaluations: evaluations spent so far in this optimiser.
    """

    generation: int
    best_fitness: float
    evaluations: int


class GeneticAlgorithm:
    """The paper's GA as an ask/tell optimiser over genomes in [-1, 1].

    Args:
        settings: operator settings.
        n_genes: genome length.
        population: population size.
        generations: generations to run, the initial population counting as the first.
        rng: the only source of randomness.
        seeds: optional (s, n_genes) genomes that replace the first s random genomes of
            the initial population (the estimation phase seeds its previous best).
    """

    def __init__(
        self,
        settings: GASettings,
        n_genes: int,
        population: int,
        generations: int,
        rng: np.random.Generator,
        seeds: np.ndarray | None = None,
    ) -> None:
        if generations < 1:
            raise ValueError(f"generations must be at least 1, got {generations}")
        self.settings = settings
        self.survivors, self.children, self.pairs = brood_sizes(settings, population)
        self.generations = generations
        self.rng = rng
        self.genomes = rng.uniform(LOW, HIGH, (population, n_genes))
        if seeds is not None:
            seeds = np.atleast_2d(np.asarray(seeds, dtype=np.float64))
            self.genomes[: seeds.shape[0]] = np.clip(seeds, LOW, HIGH)
        self.fitness = np.full(population, np.nan)
        self.generation = 1
        self.evaluations = 0
        self._pending: np.ndarray | None = None

    @property
    def done(self) -> bool:
        """Whether every generation has been evaluated."""
        return self.generation > self.generations

    @property
    def best_genome(self) -> np.ndarray:
        """The best genome evaluated so far, (n_genes,)."""
        return self.genomes[rank(self.fitness)[0]].copy()

    @property
    def best_fitness(self) -> float:
        """Its fitness."""
        return float(self.fitness[rank(self.fitness)[0]])

    def ask(self) -> np.ndarray:
        """The genomes that need a fitness, (k, n_genes)."""
        if self.done:
            raise RuntimeError("the optimiser has run all its generations")
        self._pending = np.flatnonzero(np.isnan(self.fitness))
        return self.genomes[self._pending].copy()

    def tell(self, fitness: np.ndarray) -> GenerationRecord:
        """Give the fitness of the genomes from `ask`, then breed the next generation.

        Args:
            fitness: (k,) fitness, higher is better; NaN is taken as -inf.

        Returns:
            The record of this generation.
        """
        if self._pending is None:
            raise RuntimeError("tell() without ask()")
        fitness = np.asarray(fitness, dtype=np.float64).reshape(-1)
        if fitness.shape[0] != self._pending.shape[0]:
            raise ValueError(f"expected {self._pending.shape[0]} fitness values")
        fitness = np.where(np.isnan(fitness), -np.inf, fitness)
        self.fitness[self._pending] = fitness
        self.evaluations += fitness.shape[0]
        self._pending = None
        order = rank(self.fitness)
        self.genomes, self.fitness = self.genomes[order], self.fitness[order]
        record = GenerationRecord(
            generation=self.generation,
            best_fitness=float(self.fitness[0]),
            evaluations=self.evaluations,
        )
        self.generation += 1
        if not self.done:
            self._breed()
        return record

    def _breed(self) -> None:
        s, st = self.survivors, self.settings
        winners = tournament_select(self.rng, self.fitness[:s], self.children, st.tournament)
        kids = mutate(
            self.rng, self.genomes[winners], st.mutation_rate, st.nudge, st.nudge_probability
        )
        kids = one_point_crossover(self.rng, kids, self.pairs)
        self.genomes = np.concatenate([self.genomes[:s], kids])
        self.fitness = np.concatenate([self.fitness[:s], np.full(self.children, np.nan)])


def evaluations_per_pass(population: int, generations: int, settings: GASettings) -> int:
    """Evaluations a pass costs: ``population + (generations - 1) * children``."""
    _, children, _ = brood_sizes(settings, population)
    return population + (generations - 1) * children
