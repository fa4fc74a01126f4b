"""``[exploration] trust_check = "path"``: trusted once a trial's whole path replays."""

from __future__ import annotations

import math

import numpy as np

from eea.cycle.algorithm import run_cycle
from eea.cycle.metrics import FORWARD_X
from eea.cycle.problem import Problem
from eea.cycle.trust import path_miss, replay_misses, smallest_miss
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec
from tests.helpers import after_one_trial, tiny_run
from tests.test_trust_replay import REPLAY, _heavier_torso

PATH = {**REPLAY, "trust_check": "path"}


def test_a_path_that_strays_and_comes_back_misses_by_its_largest_stray():
    t = np.linspace(0, 1, 11)
    target = np.stack([2 * t, 0 * t, 0.3 + 0 * t], axis=1)  # (11, 3): 2 m straight ahead
    sim = target.copy()
    sim[5, 1] += 0.1  # 0.1 m aside half way, back on the path at the end
    assert path_miss(target, target, FORWARD_X) == 0.0
    assert math.isclose(path_miss(target, sim, FORWARD_X), 0.1 / 2)  # the distance: no miss
    stay = target.copy()
    stay[:, 0] = 0
    assert path_miss(target, stay, FORWARD_X) == math.inf  # the replay went nowhere
    assert path_miss(target, sim, (1, 1.0)) == math.inf  # no walk along y


def test_the_truth_replays_every_path_and_a_path_misses_at_least_its_distance(robot, tiny_config):
    cfg = tiny_config(exploration={"steps": 80, **PATH})
    problem, engine = Problem.build(cfg, robot), make_engine("auto", 1)
    trials, truth = _heavier_torso(robot, problem, engine)
    assert np.all(replay_misses(problem, engine, trials, truth) < 1e-9)
    default = problem.space.encode(np.zeros(problem.space.n_genes))[0]
    paths = replay_misses(problem, engine, trials, default)
    distance = Problem.build(tiny_config(exploration={"steps": 80, **REPLAY}), robot)
    walks = replay_misses(distance, engine, trials, default)
    assert paths.shape == walks.shape == (3,)
    # both start from the same state, so the last state alone strays by the distance's miss
    assert np.all(paths >= walks - 1e-12) and np.all(paths > 1e-3)
    assert np.any(paths > 1.5 * walks)


def test_a_distance_come_true_by_chance_trusts_replay_but_not_path(robot, tiny_config):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))  # the default itself
    engine = make_engine("auto", 1)
    replay = Problem.build(
        tiny_config(run={"passes": 3}, exploration={**REPLAY, "trust_tolerance": 0.1}), robot
    )
    path = Problem.build(
        tiny_config(run={"passes": 3}, exploration={**PATH, "trust_tolerance": 0.1}), robot
    )
    for record, state in run_cycle(replay, engine, SimulatedTarget(robot, same, engine)):
        if record.replay_miss <= 0.1:  # one trial's distance replayed to 10% ...
            # ... in an estimate 0.3 kg or more off the truth (the default: all zero)
            assert np.abs(record.parameters).max() > 0.3
            paths = replay_misses(path, engine, list(state.recordings), record.estimation.genome)
            assert smallest_miss(paths) > 0.1  # no path replays
            break
    else:
        raise AssertionError("the distance check should trust a wrong estimate here")
    cycle = list(run_cycle(path, engine, SimulatedTarget(robot, same, engine)))
    assert not any(r.trusted for r, _ in cycle)


def test_a_pass_after_an_estimate_that_replays_a_path_explores_in_it_alone(robot, tiny_config):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))
    cfg = tiny_config(run={"passes": 3}, exploration={**PATH, "trust_tolerance": 0.001})
    problem, engine = Problem.build(cfg, robot), make_engine("auto", 1)
    truth = problem.space.encode(np.zeros(problem.space.n_genes))[0]
    # after one trial, the estimation seeded with the truth, which keeps it
    cycle = after_one_trial(problem, engine, SimulatedTarget(robot, same, engine), truth)
    assert [r.index for r, _ in cycle] == [2, 3]
    for record, state in cycle:
        np.testing.assert_array_equal(record.estimation.genome, truth)
        misses = replay_misses(problem, engine, list(state.recordings), truth)
        assert record.replay_miss == smallest_miss(misses) == state.replay_miss == 0.0
    assert [r.trusted for r, _ in cycle] == [False, True]
    for record, _ in cycle:  # a trusted pass explores in one simulator, the others in 3
        k = 1 if record.trusted else 3
        assert record.exploration.rollouts == k * record.exploration.evaluations


def test_path_is_an_allowed_trust_check_in_a_run(tmp_path):
    config = (
        "[run]\npasses = 2\nseed = 6\nthreads = 1\n[exploration]\npopulation = 8\n"
        'generations = 2\nsteps = 60\nensemble = 3\nensemble_source = "uncertainty"\n'
        'trust_tolerance = 0.5\ntrust_check = "path"\n[estimation]\npopulation = 8\n'
        "generations = 2\n"
    )
    out = tiny_run(tmp_path, config)
    rows = read_passes(out)
    assert all(math.isfinite(r["replay_miss"]) for r in rows)
    assert [r["predicted_sd"] == 0 for r in rows] == [False, rows[0]["replay_miss"] <= 0.5]
    assert 'trust_check = "path"' in (out / "config.toml").read_text()
