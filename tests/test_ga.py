"""The GA's operators and its ask/tell loop (SPEC §6)."""

from __future__ import annotations

import numpy as np
import pytest

from eea.search.ga import (
    GASettings,
    GeneticAlgorithm,
    brood_sizes,
    evaluations_per_pass,
    mutate,
    one_point_crossover,
    rank,
    tournament_select,
)


def sphere(genomes: np.ndarray) -> np.ndarray:
    return -np.sum((genomes - 0.3) ** 2, axis=1)


def run(ga: GeneticAlgorithm, fn=sphere) -> list:
    records = []
    while not ga.done:
        records.append(ga.tell(fn(ga.ask())))
    return records


def test_paper_settings_cost_1550_evaluations():
    assert brood_sizes(GASettings(), 100) == (50, 50, 24)
    assert evaluations_per_pass(100, 30, GASettings()) == 1550
    ga = GeneticAlgorithm(GASettings(), 17, 100, 30, np.random.default_rng(0))
    records = run(ga)
    assert len(records) == 30 and records[-1].evaluations == 1550 == ga.evaluations
    assert [r.generation for r in records] == list(range(1, 31))


def test_small_population_scales():
    assert brood_sizes(GASettings(), 20) == (10, 10, 5)
    ga = GeneticAlgorithm(GASettings(), 5, 20, 5, np.random.default_rng(0))
    run(ga)
    assert ga.evaluations == 20 + 4 * 10


def test_elitism_keeps_the_best_genome():
    ga = GeneticAlgorithm(GASettings(), 10, 20, 15, np.random.default_rng(1))
    best_so_far, best_genome = -np.inf, None
    while not ga.done:
        genomes = ga.ask()
        fitness = sphere(genomes)
        i = int(np.argmax(fitness))
        if fitness[i] > best_so_far:
            best_so_far, best_genome = fitness[i], genomes[i]
        record = ga.tell(fitness)
        assert record.best_fitness == best_so_far  # never lost
        assert any(np.array_equal(g, best_genome) for g in ga.genomes[: ga.survivors])
    np.testing.assert_array_equal(ga.best_genome, best_genome)


def test_survivors_are_not_re_evaluated():
    ga = GeneticAlgorithm(GASettings(), 4, 10, 3, np.random.default_rng(2))
    assert len(ga.ask()) == 10
    ga.tell(sphere(ga.genomes))
    assert len(ga.ask()) == 5


def test_ga_improves_a_simple_function():
    ga = GeneticAlgorithm(
        GASettings(mutation_rate=0.1, nudge=0.01), 6, 40, 40, np.random.default_rng(3)
    )
    records = run(ga)
    assert records[-1].best_fitness > records[0].best_fitness
    assert records[-1].best_fitness > -0.05


def test_same_seed_same_search():
    a = GeneticAlgorithm(GASettings(), 8, 12, 6, np.random.default_rng(9))
    b = GeneticAlgorithm(GASettings(), 8, 12, 6, np.random.default_rng(9))
    run(a), run(b)
    np.testing.assert_array_equal(a.genomes, b.genomes)
    np.testing.assert_array_equal(a.fitness, b.fitness)


def test_seeds_enter_the_initial_population():
    seed = np.full(17, 0.25)
    ga = GeneticAlgorithm(GASettings(), 17, 10, 2, np.random.default_rng(0), seeds=seed)
    np.testing.assert_array_equal(ga.ask()[0], seed)


def test_nan_fitness_ranks_last():
    np.testing.assert_array_equal(rank(np.array([0.5, np.nan, 2.0, 0.5])), [2, 0, 3, 1])


def test_tournament_of_everyone_picks_the_best():
    rng = np.random.default_rng(0)
    fitness = np.array([0.1, 0.9, 0.5, 0.3])
    np.testing.assert_array_equal(tournament_select(rng, fitness, 20, 4), 1)
    # size 3 of 4 never picks the worst (it always faces a better contestant)
    assert 0 not in tournament_select(rng, fitness, 500, 3)


def test_mutation_rates():
    rng = np.random.default_rng(0)
    g = rng.uniform(-0.5, 0.5, (50, 68))
    np.testing.assert_array_equal(mutate(rng, g, 0.0, 1e-4), g)
    nudged = mutate(rng, g, 1.0, 1e-4, nudge_probability=1.0)
    np.testing.assert_allclose(np.abs(nudged - g), 1e-4, rtol=1e-9)
    replaced = mutate(rng, g, 1.0, 1e-4, nudge_probability=0.0)
    assert (np.abs(replaced - g) > 1e-4).mean() > 0.99
    assert replaced.min() >= -1 and replaced.max() <= 1
    frac = (mutate(rng, g, 0.01, 1e-4) != g).mean()
    assert 0.005 < frac < 0.015


def test_nudges_are_clipped_to_the_range():
    rng = np.random.default_rng(0)
    g = np.ones((4, 10))
    out = mutate(rng, g, 1.0, 0.5, nudge_probability=1.0)
    assert out.max() <= 1.0 and set(np.unique(out)) <= {0.5, 1.0}


def test_crossover_swaps_tails_of_disjoint_pairs():
    rng = np.random.default_rng(4)
    g = np.arange(10 * 6, dtype=float).reshape(10, 6)
    out = one_point_crossover(rng, g, 4)
    changed = [i for i in range(10) if not np.array_equal(out[i], g[i])]
    assert len(changed) == 8  # cut points lie between genes: every paired genome changes
    for col in range(6):  # genes only move between rows, never change
        assert sorted(out[:, col]) == sorted(g[:, col])
    for row in out:  # each child is a head of one parent and the tail of another
        sources = (row // 6).astype(int)
        cut = np.flatnonzero(np.diff(sources))
        assert len(cut) <= 1


def test_too_small_population_is_refused():
    with pytest.raises(ValueError, match="too small"):
        brood_sizes(GASettings(), 4)  # 2 survivors < tournament of 3
