"""The multistart estimation: carried hypotheses and a fresh restart every pass."""

from __future__ import annotations

import numpy as np
import pytest

from eea.robot.simparams import EstimationSpace
from eea.search.alternating import snap
from eea.search.multistart import HYPOTHESES, hypotheses, multistart_search, same_basin
from tests.helpers import one_hypothesis, toy_space


def _space(masses: int = 3, lags: int = 1) -> EstimationSpace:
    return toy_space(masses, lags, max_lag=10.0)


SPACE = _space()
WRONG, RIGHT = np.full(3, 0.6), np.full(3, -0.6)
LAG = float(SPACE.encode(np.array([0.0, 0.0, 0.0, 7.0]))[0, 3])


def two_basins(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A wide wrong basin (best 0.97) and, 2 gene units away, a narrower right one (1.0)."""
    x, lag = g[:, :3], SPACE.decode(g)[:, 3]
    wrong = 0.97 * np.exp(-((x - WRONG) ** 2).sum(axis=1) / (2 * 0.35**2))
    right = np.exp(-((x - RIGHT) ** 2).sum(axis=1) / (2 * 0.25**2))
    return np.maximum(wrong, right) - 0.01 * np.abs(lag - 7), np.zeros(len(g), bool)


def _chain(name: str, seed: int, passes: int) -> list[float]:
    """The best fitness after each pass, every pass from the last (as a run chains them)."""
    start = np.r_[WRONG, LAG]  # the trap: where an earlier pass left the estimate
    x, carried, best = start, start[None], []
    for p in range(1, passes + 1):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(p, 1)))
        if name == "alternating":
            g, f, spent, _ = one_hypothesis(two_basins, SPACE, 1550, 100, rng, x)
        else:
            g, f, spent, _ = multistart_search(two_basins, SPACE, 1550, 100, rng, carried)
        assert spent == 1550
        x, carried = g[0], g
        best.append(float(f[0]))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_a_trap_the_alternating_search_keeps_is_left_within_six_passes(seed):
    assert max(_chain("alternating", seed, 6)) < 0.971  # it refines the wrong basin
    best = _chain("multistart", seed, 6)
    assert best[-1] > 0.999  # a restart found the right basin, and it was kept
    assert all(b >= a for a, b in zip(best, best[1:]))  # a carried estimate is never lost


def test_deterministic_from_its_generator_and_exactly_at_budget():
    carried = np.array([np.r_[WRONG, LAG], np.r_[RIGHT + 0.5, LAG]])
    a = multistart_search(two_basins, SPACE, 1550, 10, np.random.default_rng(3), carried)
    b = multistart_search(two_basins, SPACE, 1550, 10, np.random.default_rng(3), carried)
    c = multistart_search(two_basins, SPACE, 1550, 10, np.random.default_rng(4), carried)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    assert a[2] == 1550 and a[0].shape[1] == 4 and len(a[0]) >= 10
    assert a[1][0] == max(a[1])  # the estimate is the best genome evaluated


@pytest.mark.parametrize("budget", [4, 7, 25, 90, 400])
def test_any_budget_is_kept_and_lags_stay_on_their_grid(budget):
    g, f, spent, _ = multistart_search(two_basins, SPACE, budget, 5, np.random.default_rng(1))
    assert spent <= budget
    assert np.array_equal(snap(SPACE, g), g)
    assert np.isfinite(f[0])


def test_the_population_begins_with_distinct_hypotheses_best_first():
    g, f, _, _ = multistart_search(
        two_basins, SPACE, 1550, 20, np.random.default_rng(2), np.array([np.r_[WRONG, LAG]])
    )
    heads = hypotheses(SPACE, g)
    assert 1 <= len(heads) <= HYPOTHESES
    assert np.array_equal(heads, g[: len(heads)])  # the first rows are the hypotheses
    for i in range(len(heads)):
        for j in range(i):
            assert not same_basin(SPACE, heads[i], heads[j])
    assert np.all(np.diff(f[: len(heads)]) <= 0)


def test_an_unstable_candidate_never_becomes_a_hypothesis():
    def unstable_near_the_right_basin(g):
        f, _ = two_basins(g)
        bad = np.abs(g[:, :3] - RIGHT).max(axis=1) < 0.3
        return np.where(bad, 5.0, f), bad  # a blow-up that would score "best"

    g, f, _, unstable = multistart_search(
        unstable_near_the_right_basin,
        SPACE,
        1550,
        10,
        np.random.default_rng(0),
        np.array([np.r_[RIGHT, LAG]]),
    )
    assert unstable > 0
    assert np.isfinite(f[0]) and f[0] <= 1.0
    assert np.abs(g[0, :3] - RIGHT).max() >= 0.3


def _result(genomes, fitness):
    from eea.search.base import SearchResult

    g, f = np.array(genomes, dtype=float), np.array(fitness, dtype=float)
    return SearchResult(g[0], float(f[0]), len(g), len(g), 0, g, f)


def test_estimate_status_says_when_an_estimate_cannot_be_trusted():
    from eea.cycle.estimation import estimate_status

    best = np.r_[RIGHT, LAG]
    near = best + np.r_[0.05, 0.0, 0.0, 0.0]  # the same basin: within 0.1 gene units
    other_basin = np.r_[WRONG, LAG]
    other_lag = SPACE.encode(SPACE.decode(best) + np.array([0, 0, 0, 3.0]))[0]
    # the recordings fit worse than an earlier pass's estimate fitted its own: misfit
    assert estimate_status(SPACE, _result([best], [0.985]), best_before=0.999) == "misfit"
    assert estimate_status(SPACE, _result([best], [0.9985]), best_before=0.999) == "ok"
    assert estimate_status(SPACE, _result([best], [0.5]), best_before=-np.inf) == "ok"
    # another basin (masses elsewhere, or another lag) scoring as well: ambiguous
    for rival in (other_basin, other_lag):
        assert estimate_status(SPACE, _result([best, rival], [0.99995, 0.9999]), 0.99) == (
            "ambiguous"
        )  # within 1e-4 (uncertainty_tolerance) of the best
        assert estimate_status(SPACE, _result([best, rival], [0.9999, 0.9995]), 0.99) == "ok"
        assert estimate_status(SPACE, _result([best, rival], [0.9999, 0.99]), 0.99) == "ok"
    assert estimate_status(SPACE, _result([best, near], [0.9999, 0.9999]), 0.99) == "ok"
    # a noisy target, its repeat fitness measured by retests: noise explains a drop below
    # earlier passes, not a fit worse than the robot's fit to itself
    noisy = _result([best], [0.95])
    assert estimate_status(SPACE, noisy, best_before=0.96) == "misfit"  # no retests yet
    assert estimate_status(SPACE, noisy, best_before=0.96, repeat=0.94) == "ok"
    assert estimate_status(SPACE, noisy, best_before=0.96, repeat=0.9505) == "ok"
    assert estimate_status(SPACE, noisy, best_before=0.90, repeat=0.952) == "misfit"


SPARSE = _space(masses=9, lags=0)
SPARSE_TRUTH = np.r_[np.full(7, -1.0), -0.2, 0.5]  # 7 masses as the model has them (0 kg)


def sparse_fit(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A peaked landscape (as the recorded sensor series make it: a gene a quarter of its
    range off costs a few hundredths) whose best, 1.0, has 7 of its 9 genes at the
    model's value, the lower bound."""
    return 1.0 - 0.03 * np.sqrt(np.abs(g - SPARSE_TRUTH)).sum(axis=1), np.zeros(len(g), bool)


def _sparse_chain(seed: int, sparse: bool) -> tuple[np.ndarray, float]:
    g = None
    for p in range(3):  # three passes, chained
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(p,)))
        g, f, spent, _ = multistart_search(sparse_fit, SPARSE, 2325, 10, rng, g, sparse=sparse)
        assert spent == 2325
    return g[0], float(f[0])


@pytest.mark.parametrize("seed", range(3))
def test_the_sparse_search_finds_a_truth_mostly_at_the_models_values_exactly(seed):
    best, f = _sparse_chain(seed, sparse=True)
    masses = SPARSE.decode(best)[0]
    assert (masses[:7] == 0.0).all()  # exactly 0 kg added, not near it
    assert np.abs(best - SPARSE_TRUTH).max() < 0.01 and f > 0.99
    plain, f_plain = _sparse_chain(seed, sparse=False)  # trapped: its CMA-ES never reaches
    assert (SPARSE.decode(plain)[0][:7] > 0.0).all() and f_plain < f  # the bound
