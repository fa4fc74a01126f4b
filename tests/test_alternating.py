"""The multistart search's alternating moves: lag sweeps between CMA-ES runs on the masses."""

from __future__ import annotations

import numpy as np
import pytest

from eea.config import from_dict
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.robot.build import robot_for
from eea.robot.simparams import EstimationSpace, estimation_space
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget, parse_target
from eea.search.alternating import snap, sweep_grids
from tests.helpers import one_hypothesis, toy_space

NO = np.zeros(0, bool)


def _space(masses: int = 3, lags: int = 2) -> EstimationSpace:
    return toy_space(masses, lags)


def _coupled(space: EstimationSpace, truth: np.ndarray):
    """A known optimum where a wrong lag moves the best masses (as a closed loop does)."""
    lag = space.is_lag

    def evaluate(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        wrong = np.abs(g[:, lag] - truth[lag]).sum(axis=1)  # gene units, 0.1 per step
        best_masses = truth[~lag] + 0.5 * wrong[:, None]  # elsewhere when the lags are wrong
        misfit = np.abs(g[:, ~lag] - best_masses).sum(axis=1)
        return -(misfit + 0.02 * wrong), np.zeros(len(g), bool)

    return evaluate


def test_sweeps_and_cmaes_find_a_coupled_optimum_exactly_within_the_budget():
    space = _space()
    truth = snap(space, np.array([0.37, -0.62, 0.81, -0.4, 0.7]))
    g, f, evaluations, unstable = one_hypothesis(
        _coupled(space, truth), space, 1550, 10, np.random.default_rng(0)
    )
    assert evaluations == 1550 and unstable == 0 and g.shape == (10, 5)
    assert np.array_equal(g[0, 3:], truth[3:])  # both lags exact
    assert np.abs(g[0, :3] - truth[:3]).max() < 1e-4
    assert f[0] == f.max() and np.all(np.diff(f) <= 0)


def test_the_search_is_deterministic_from_its_generator_and_starts_where_told():
    space = _space()
    truth = snap(space, np.array([0.1, 0.2, 0.3, 0.5, -0.5]))
    evaluate = _coupled(space, truth)
    a = one_hypothesis(evaluate, space, 300, 5, np.random.default_rng(4))
    b = one_hypothesis(evaluate, space, 300, 5, np.random.default_rng(4))
    c = one_hypothesis(evaluate, space, 300, 5, np.random.default_rng(5))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    seen: list[np.ndarray] = []

    def spy(g):
        seen.append(g)
        return evaluate(g)

    one_hypothesis(spy, space, 300, 5, np.random.default_rng(4), start=truth)
    assert np.array_equal(seen[0], truth[None])  # the previous estimate is scored first
    assert sum(len(s) for s in seen) == 300


def test_sweep_grids_cover_every_lag_or_a_window_that_fits():
    space = _space(masses=1, lags=3)
    x = snap(space, np.array([0.0, -1.0, 0.0, 1.0]))  # lags 0, 10, 20
    full = sweep_grids(space, x, 63)
    assert [j for j, _ in full] == [1, 2, 3] and all(len(v) == 21 for _, v in full)
    window = sweep_grids(space, x, 30)  # 10 a lag: +-4 steps, cut at the range's ends
    lags = [np.rint((v + 1) / 2 * 20).astype(int).tolist() for _, v in window]
    assert lags == [list(range(0, 5)), list(range(6, 15)), list(range(16, 21))]
    assert sweep_grids(space, x, 8) == []  # not even one neighbour a lag
    assert sweep_grids(_space(lags=0), np.zeros(3), 100) == []


def test_any_budget_is_kept_and_every_lag_stays_on_its_grid():
    space = _space()
    evaluate = _coupled(space, snap(space, np.array([0.3, 0.1, -0.2, 0.5, -0.5])))
    for budget in (1, 2, 3, 7, 20, 41, 90):
        g, f, evaluations, _ = one_hypothesis(
            evaluate, space, budget, 4, np.random.default_rng(budget)
        )
        assert evaluations <= budget and len(g) == min(4, evaluations)
        assert np.array_equal(snap(space, g), g)
    only_lags = _space(masses=0, lags=2)
    truth = snap(only_lags, np.array([0.2, -0.6]))  # lags 12 and 4
    g, _, evaluations, _ = one_hypothesis(
        _coupled(only_lags, truth), only_lags, 200, 1, np.random.default_rng(0)
    )
    assert np.array_equal(g[0], truth) and evaluations <= 200  # sweeps alone, to the end


def test_an_unstable_candidate_never_becomes_the_estimate():
    space = _space(masses=2, lags=1)
    truth = snap(space, np.array([0.5, 0.5, 0.0]))
    evaluate = _coupled(space, truth)

    def unstable_near_truth(g):
        f, _ = evaluate(g)
        bad = np.abs(g[:, :2] - truth[:2]).max(axis=1) < 0.05
        return np.where(bad, np.nan, f), bad

    g, f, evaluations, unstable = one_hypothesis(
        unstable_near_truth, space, 400, 400, np.random.default_rng(1)
    )
    assert unstable > 0 and np.isfinite(f[0])
    assert np.abs(g[0, :2] - truth[:2]).max() >= 0.05
    assert np.isneginf(f[-unstable:]).all()


def _quadruped_estimate(optimizer: str, unknowns: list[dict], hidden: list[dict]):
    """The quadruped's estimation of ``unknowns`` from 3 random controllers' trials on a
    target with the ``hidden`` values: (the estimate's fitness, (p,) its decoded values,
    its evaluations)."""
    est = {"population": 20, "generations": 60, "optimizer": optimizer}
    config = from_dict({"run": {"threads": 1}, "estimation": est | {"parameters": unknowns}})
    robot = robot_for(config)
    engine = make_engine("auto", 1)
    target = SimulatedTarget(robot, parse_target({"target": {"parameters": hidden}}, "h"), engine)
    rng = np.random.default_rng(2)
    recordings = [target.trial(rng.uniform(-1, 1, robot.shape.weights), 20) for _ in range(3)]
    found = estimate(Problem.build(config, robot), engine, recordings, np.random.default_rng(0))
    values = estimation_space(config, robot).decode(found.genome)[0]
    return found.fitness, values, found.evaluations


@pytest.mark.parametrize(
    ("optimizer", "hidden_lags", "budget"),
    [
        ("multistart", (3, 14), 915),  # 1.5 times the GA's budget: 20 + 59 x 10
        ("multistart", (17, 0), 915),
    ],
)
def test_hidden_masses_and_lags_of_the_quadruped_are_recovered(optimizer, hidden_lags, budget):
    """Known answer on the physics: torso +1.3 kg, a lower leg +0.4 kg, two lags, 3 trials."""
    unknowns = [
        {"kind": "body_mass", "body": "torso", "range": [0.0, 3.0]},
        {"kind": "body_mass", "body": "lower_left", "range": [0.0, 3.0]},
        {"kind": "sensor_lag", "sensor": "T2", "range": [0, 20]},
        {"kind": "sensor_lag", "sensor": "A1", "range": [0, 20]},
    ]
    hidden = [
        {"kind": "body_mass", "body": "torso", "value": 1.3},
        {"kind": "body_mass", "body": "lower_left", "value": 0.4},
        {"kind": "sensor_lag", "sensor": "T2", "value": hidden_lags[0]},
        {"kind": "sensor_lag", "sensor": "A1", "value": hidden_lags[1]},
    ]
    _, (torso, leg, t2, a1), evaluations = _quadruped_estimate(optimizer, unknowns, hidden)
    assert evaluations == budget
    assert (t2, a1) == hidden_lags
    assert abs(torso - 1.3) < 0.02 and abs(leg - 0.4) < 0.02


def test_the_sparse_search_recovers_a_sparse_truth_of_the_quadruped_exactly():
    """Known answer on the physics: of five unknowns only the torso (+1.3 kg) and one lag
    (A1 4 steps) differ from the model, the other two masses at their range's bound (0 kg
    added). The sparse search finds them there exactly; the plain one stops near them."""
    unknowns = [
        {"kind": "body_mass", "body": b, "range": [0.0, 3.0]}
        for b in ("torso", "lower_left", "upper_right")
    ] + [{"kind": "sensor_lag", "sensor": s, "range": [0, 20]} for s in ("T2", "A1")]
    hidden = [
        {"kind": "body_mass", "body": "torso", "value": 1.3},
        {"kind": "sensor_lag", "sensor": "A1", "value": 4},
    ]
    fitness, (torso, lower_left, upper_right, t2, a1), _ = _quadruped_estimate(
        "multistart_sparse", unknowns, hidden
    )
    assert lower_left == 0.0 and upper_right == 0.0 and (t2, a1) == (0, 4)
    assert abs(torso - 1.3) < 0.005 and fitness > 0.9999
    plain_fitness, plain, _ = _quadruped_estimate("multistart", unknowns, hidden)
    assert plain_fitness < fitness and plain[1:3].max() > 0.0
