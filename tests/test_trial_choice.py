"""Choosing the target trial: the paper's best, or the controller the models disagree on."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.algorithm import run_cycle
from eea.cycle.problem import Problem
from eea.cycle.trial_choice import disagreement, pick
from eea.rollout import CEngine, NumpyEngine, load_error
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec


def test_disagreement_is_the_variance_across_models():
    series = np.zeros((3, 2, 4, 2))  # 3 controllers, 2 models, 4 steps, 2 sensors
    series[1, 1, 2, 0] = 1.0  # controller 1: the models differ by 1 at one value of 8
    series[2, :, :, :] = 5.0  # controller 2: both models agree on something else
    np.testing.assert_allclose(disagreement(series), [0.0, 0.25 / 8, 0.0])


def test_pick_follows_each_rule_on_a_hand_made_case():
    distance = np.array([10.0, 9.0, 4.0, 8.0])  # best first
    spread = np.array([0.1, 0.2, 0.9, 0.2])
    assert pick("best", distance, spread) == 0
    assert pick("disagreement", distance, spread) == 2  # the largest disagreement
    # controller 2 walks less than half the best: among the useful ones, 1 and 3 tie on
    # disagreement and the better distance wins
    assert pick("best_informative", distance, spread) == 1
    assert pick("disagreement", distance, None) == 0  # no models yet: the best
    spread[0] = -np.inf  # unstable in some model: never chosen for its disagreement
    assert pick("disagreement", distance, spread) == 2
    with pytest.raises(ValueError, match="trial_choice must be one of"):
        pick("random", distance, spread)


@pytest.mark.parametrize("rule", ["disagreement", "best_informative"])
def test_cycle_tries_the_chosen_controller(robot, tiny_config, rule):
    cfg = tiny_config(run={"passes": 3}, exploration={"trial_choice": rule})
    engine = NumpyEngine(1) if load_error() else CEngine(1)
    spec = TargetSpec("t", robot.default_masses + 0.7, np.array([2, 0, 3, 1, 4, 0, 2, 1]))
    target = SimulatedTarget(robot, spec, engine)
    records = [r for r, _ in run_cycle(Problem.build(cfg, robot), engine, target)]
    assert records[0].trial_rank == 0  # pass 1: no estimation models yet
    for r in records:
        assert np.array_equal(r.controller, r.exploration.population[r.trial_rank])
        assert np.array_equal(r.recording.controller, r.controller)
    if rule == "disagreement":  # (best_informative may keep the best: `pick` is tested above)
        assert any(r.trial_rank > 0 for r in records[1:])  # the models disagreed elsewhere


def test_trial_rank_is_written(tmp_path):
    from eea.cli import main

    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[run]\npasses = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
        'steps = 40\ntrial_choice = "disagreement"\n[estimation]\npopulation = 8\n'
        "generations = 2\n"
    )
    assert main(["run", "--out", str(tmp_path / "r"), "--config", str(cfg), "--quiet"]) == 0
    assert [r["trial_rank"] for r in read_passes(tmp_path / "r")][0] == 0


@pytest.mark.slow
def test_a_run_begun_before_a_column_existed_resumes_with_its_own_columns(tmp_path):
    import csv
    import json

    from eea.runs.checkpoint import read_checkpoint, resume_state, write_checkpoint
    from tests.helpers import eea, killed_run

    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[run]\npasses = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
        "steps = 40\n[estimation]\npopulation = 8\ngenerations = 2\n"
    )
    out = tmp_path / "r"
    killed_run("written:1", "--out", str(out), "--config", str(cfg))
    state = resume_state(out, read_checkpoint(out))
    rows = list(csv.reader(open(out / "passes.csv")))
    drop = rows[0].index("trial_rank")
    old = [[v for i, v in enumerate(r) if i != drop] for r in rows]  # as an older eea wrote
    with open(out / "passes.csv", "w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(old)
    write_checkpoint(out, state, json.loads((out / "run.json").read_text())["engine"])
    done = eea("resume", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    after = list(csv.reader(open(out / "passes.csv")))
    assert after[0] == old[0] and after[1] == old[1] and len(after) == 3
