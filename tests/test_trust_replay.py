"""``[exploration] trust_check = "replay"``: trusted once the new estimate replays a trial."""

from __future__ import annotations

import json
import math

import numpy as np

from eea.cycle.algorithm import miss, run_cycle
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.cycle.trust import replay_misses, smallest_miss
from eea.rollout import make_engine
from eea.runs.checkpoint import resume_state
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec
from tests.helpers import refused_config, resumes_bit_for_bit, tiny_run

REPLAY = {"ensemble": 3, "ensemble_source": "uncertainty", "trust_check": "replay"}


def _trials(robot, engine, spec: TargetSpec, n: int, steps: int, seed: int = 0):
    target = SimulatedTarget(robot, spec, engine)
    rng = np.random.default_rng(seed)
    weights = robot.shape.weights
    return [target.trial(rng.uniform(-1, 1, weights), steps) for _ in range(n)]


def _heavier_torso(robot, problem: Problem, engine, steps: int = 80):
    """3 random trials of a target whose torso is 0.6 kg heavier, sensors 2 and 5 late by
    2 and 1 steps (values the estimation space can hold), and its truth's (genes,) genome."""
    space = problem.space
    heavier = robot.default_masses.copy()
    heavier[0] += 0.6
    spec = TargetSpec("t", heavier, np.array([0, 2, 0, 0, 1, 0, 0, 0]))
    truth = np.zeros(space.n_genes)
    truth[space.names.index("mass_increase_1")] = 0.6
    truth[space.names.index("lag_2")], truth[space.names.index("lag_5")] = 2, 1
    genome = space.encode(truth)[0]
    np.testing.assert_allclose(space.decode(genome)[0], truth, atol=1e-12)
    return _trials(robot, engine, spec, 3, steps), genome


def test_the_truth_replays_every_trial_exactly_and_another_estimate_does_not(robot, tiny_config):
    cfg = tiny_config(exploration={"steps": 80, **REPLAY})
    problem, engine = Problem.build(cfg, robot), make_engine("auto", 1)
    space = problem.space
    trials, genome = _heavier_torso(robot, problem, engine)
    exact = replay_misses(problem, engine, trials, genome)
    assert exact.shape == (3,) and np.all(exact < 1e-9)
    default = space.encode(np.zeros(space.n_genes))[0]
    wrong = replay_misses(problem, engine, trials, default)
    assert np.all(wrong > 1e-3)
    # what a plain loop measures: each controller in the default simulator, alone
    for trial, m in zip(trials, wrong):
        walk = engine.rollout(robot, space.simulators(default), trial.controller[None], 80)
        assert m == miss(trial.distance, float(forward_distance(walk.com[0], robot.forward)))
    assert smallest_miss(wrong) == wrong.min()
    assert (
        smallest_miss(np.array([math.nan])) == math.inf and smallest_miss(np.zeros(0)) == math.inf
    )


def test_a_pass_after_an_estimate_that_replays_a_trial_explores_in_it_alone(robot, tiny_config):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))  # the default itself
    cfg = tiny_config(run={"passes": 3}, exploration={**REPLAY, "trust_tolerance": 0.1})
    problem, engine = Problem.build(cfg, robot), make_engine("auto", 1)
    cycle = list(run_cycle(problem, engine, SimulatedTarget(robot, same, engine)))
    for record, state in cycle:
        trials = list(state.recordings)
        misses = replay_misses(problem, engine, trials, record.estimation.genome)
        assert record.replay_miss == smallest_miss(misses) == state.replay_miss
    trusted = [r.trusted for r, _ in cycle]
    assert trusted == [False] + [s.replay_miss <= 0.1 for _, s in cycle[:2]]
    # trusted where the last trial missed its own prediction by more than the tolerance
    assert any(t and before.last_gap > 0.1 for t, (_, before) in zip(trusted[1:], cycle))
    for record, _ in cycle:  # a trusted pass explores in one simulator, the others in 3
        k = 1 if record.trusted else 3
        assert record.exploration.rollouts == k * record.exploration.evaluations
    # the last-trial rule on the same run asks nothing of the replays
    last = tiny_config(run={"passes": 1}, exploration={**REPLAY, "trust_check": "last"})
    ((record, state),) = run_cycle(
        Problem.build(last, robot), engine, SimulatedTarget(robot, same, engine)
    )
    assert math.isnan(record.replay_miss) and state.replay_miss == math.inf


CONFIG = (
    "[run]\npasses = 3\nseed = 6\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    'steps = 60\nensemble = 3\nensemble_source = "uncertainty"\ntrust_tolerance = 0.5\n'
    'trust_check = "replay"\n[estimation]\npopulation = 8\ngenerations = 2\n'
)


def test_a_run_that_trusts_by_replay_resumes_bit_for_bit(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    rows = read_passes(out)
    assert [r["predicted_sd"] == 0 for r in rows] == [
        False,
        rows[0]["replay_miss"] <= 0.5,
        rows[1]["replay_miss"] <= 0.5,
    ]
    assert all(math.isfinite(r["replay_miss"]) for r in rows) and rows[-1]["predicted_sd"] == 0
    doc = json.loads((out / "checkpoint.json").read_text())
    assert resume_state(out, doc).replay_miss == rows[-1]["replay_miss"]
    resumes_bit_for_bit(tmp_path, CONFIG, out)


def test_an_unknown_trust_check_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, '[exploration]\ntrust_check = "every"\n')
    assert "trust_check" in err and "last" in err and "replay" in err
