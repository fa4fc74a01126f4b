"""The sparse search (`eea.search.sparse`): one unknown freed at a time, from the model."""

from __future__ import annotations

import numpy as np

from eea.robot.simparams import EstimationSpace
from eea.search.alternating import PassSearch, snap
from eea.search.sparse import forward_select, sparse_search
from tests.helpers import toy_space


def _landscape(space: EstimationSpace, truth: np.ndarray, width: float, decoy: float):
    """A known optimum whose fitness is a narrow peak with a decoy, and a wide guide.

    Fitness: exp(-d2 / width) where d2 is the squared gene distance from the truth's
    continuous genes (lags wrong: 0), plus ``decoy`` x a narrow bump where gene 0 (a mass
    the truth leaves at the model's value) is at +0.5: alone, the wrong mass pays more
    than the right one does. Guide: 1 - d2, less 0.1 per wrong lag.
    """
    lag = space.is_lag

    def evaluate(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d2 = ((g[:, ~lag] - truth[~lag]) ** 2).sum(axis=1)
        wrong = (np.abs(g[:, lag] - truth[lag]) > 1e-9).sum(axis=1)
        bump = decoy * np.exp(-((g[:, 0] - 0.5) ** 2) / 0.01)
        fitness = np.exp(-d2 / width) * (wrong == 0) + bump
        return fitness, np.zeros(len(g), bool), 1.0 - d2 - 0.1 * wrong

    return evaluate


def test_the_guide_frees_the_right_unknowns_where_the_fitness_prefers_a_stand_in():
    """Two masses off the model (one near the top of its range) and a lag: exact, every
    other gene at the model's value, although gene 0 alone fits better than either."""
    space = toy_space(masses=5)
    truth = space.unchanged.copy()
    truth[[2, 4]] = [-0.35, 0.9]
    truth[5] = 0.4  # lag 14 of 0..20
    truth = snap(space, truth)
    evaluate = _landscape(space, truth, width=0.02, decoy=0.35)
    g, f, evaluations, unstable = sparse_search(evaluate, space, 2000, 10, np.random.default_rng(0))
    assert evaluations == 2000 + 10 * 16 and unstable == 0 and g.shape == (10, 7)
    assert np.array_equal(g[0, [0, 1, 3, 6]], space.unchanged[[0, 1, 3, 6]])
    assert g[0, 5] == truth[5]
    assert np.abs(g[0, [2, 4]] - truth[[2, 4]]).max() < 1e-3 and f[0] > 0.999
    assert np.all(np.diff(f) <= 0)


def test_a_small_difference_between_the_coarse_grid_values_is_found_on_the_fine_grid():
    """A 0.29 kg payload (gene -0.8085) under a guide too narrow for the 9 values' steps of
    0.375 kg: the 33 values find it; nothing else moves."""
    space = toy_space(masses=8, lags=1)
    truth = space.unchanged.copy()
    truth[1] = -0.8085
    lag = space.is_lag

    def evaluate(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d2 = ((g[:, ~lag] - truth[~lag]) ** 2).sum(axis=1)
        guide = 1.0 - np.minimum(d2 / 0.01**2, 1.0)  # 0 beyond 0.01 gene units
        return guide, np.zeros(len(g), bool), guide

    g, f, _, _ = sparse_search(evaluate, space, 600, 5, np.random.default_rng(1))
    assert abs(g[0, 1] - truth[1]) < 1e-3 and f[0] > 0.999
    assert np.array_equal(np.delete(g[0], 1), np.delete(space.unchanged, 1))


def test_the_sparse_search_is_deterministic_from_its_generator():
    space = toy_space(masses=5)
    truth = space.unchanged.copy()
    truth[[1, 3]] = [0.2, -0.5]
    evaluate = _landscape(space, truth, width=0.05, decoy=0.0)
    a = sparse_search(evaluate, space, 700, 5, np.random.default_rng(3))
    b = sparse_search(evaluate, space, 700, 5, np.random.default_rng(3))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2:] == b[2:]


def _stand_in(space: EstimationSpace):
    """Two leg masses of +1.5 kg (genes 2 and 4 at 0) that a torso mass (gene 0) alone
    explains better than either of them alone: the trials see (u0 + u2 + u4, u2 - u4,
    0.3 (u2 + u4 - u0), u1, u3) of the masses added u (kg); the guide is minus the squared
    error, the fitness exp(-error / 0.01)."""

    def features(g: np.ndarray) -> np.ndarray:
        u = (g[:, :5] + 1.0) * 1.5
        return np.stack(
            [u[:, 0] + u[:, 2] + u[:, 4], u[:, 2] - u[:, 4], 0.3 * (u[:, 2] + u[:, 4] - u[:, 0])]
            + [u[:, 1], u[:, 3]],
            axis=1,
        )

    truth = space.unchanged.copy()
    truth[[2, 4]] = 0.0
    want = features(truth[None])

    def evaluate(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        err = ((features(g) - want) ** 2).sum(axis=1)
        return np.exp(-err / 0.01), np.zeros(len(g), bool), -err

    return truth, evaluate


def test_the_first_stage_frees_two_masses_together_where_a_stand_in_fits_either_alone():
    """The pair stage finds both leg masses exactly (the torso at the model's value);
    freeing one gene at a time with as many evaluations frees the torso first and ends
    short of the truth's fit."""
    space = toy_space(masses=5, lags=1)
    truth, evaluate = _stand_in(space)
    g, f, evaluations, _ = sparse_search(evaluate, space, 600, 5, np.random.default_rng(2))
    assert evaluations == 600 + 10 * 16  # the pass's budget and the 10 pairs' 4 x 4 values
    assert np.abs(g[0] - truth).max() < 1e-3 and f[0] > 0.999
    assert g[0, 0] == space.unchanged[0]
    single = PassSearch(evaluate, space.unchanged.copy(), evaluations, reach_bounds=True)
    freed = forward_select(single, space, 7)
    assert freed[0] == 0 and single.fx < 0.99
