"""Falls are failures: a rollout ends at its fall, its controller ranks last, never a champion."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eea.cli import main
from eea.config import preset_config
from eea.cycle.exploration import explore
from eea.cycle.metrics import FALL_SCORE, forward_distance
from eea.cycle.problem import Problem
from eea.cycle.trial import Recording
from eea.robot.build import build_robot
from eea.robot.health import tilt_degrees
from eea.robot.simparams import SimParams
from eea.robot.spec import RobotSpec
from eea.rollout import CEngine, NumpyEngine, load_error
from eea.runs.ledger import Ledger
from eea.runs.store import read_passes
from eea.runs.target_program import TrialError, parse_recording, recording_json
from tests.conftest import ENGINE_NAMES, make
from tests.helpers import refused_config, tiny_run

STRICT = RobotSpec(fall_height=0.97)  # the torso's first dip below 97% of its start: a fall


def _random(robot, n: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    return SimParams.default(robot).tile(n), rng.uniform(-1, 1, (n, robot.shape.weights))


def test_the_default_rule_is_derived_from_the_start_pose():
    robot = build_robot()
    health = robot.health
    assert health.on and health.start_tilt == pytest.approx(0.0, abs=1e-9)
    assert health.z_min == pytest.approx(0.3 * health.start_height)  # fall_height 0.3
    assert tilt_degrees(health.cos_tilt) == pytest.approx(60.0)  # max_tilt 60
    assert not build_robot(RobotSpec(fall_height=0.0, max_tilt=180.0)).health.on
    paper = preset_config("paper").robot
    assert (paper.fall_height, paper.max_tilt) == (0.0, 180.0)  # the paper counts every walk


@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_a_rollout_ends_at_its_first_fall(name):
    robot = build_robot(STRICT)
    sims, controllers = _random(robot, 12)
    result = make(name).rollout(robot, sims, controllers, 60)
    fell = result.fell
    assert ((fell >= 0).sum() >= 6) and (fell < 0).any()  # most dip, some do not
    free = make(name).rollout(build_robot(RobotSpec(fall_height=0.0)), sims, controllers, 60)
    assert (free.fell == -1).all()
    for i in np.flatnonzero(fell >= 0):
        t = int(fell[i])
        # the same rollout up to the fall, then held: the centre of mass stays, nothing more
        np.testing.assert_array_equal(result.com[i, : t + 1], free.com[i, : t + 1])
        assert (result.com[i, t + 1 :] == result.com[i, t]).all()
        assert not result.sensors[i, t + 1 :].any() and not result.motors[i, t + 1 :].any()
        np.testing.assert_array_equal(result.sensors[i, : t + 1], free.sensors[i, : t + 1])


@pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")
@pytest.mark.parametrize("spec", [STRICT, RobotSpec(fall_height=0.0, max_tilt=3.0)])
def test_both_engines_end_the_same_rollouts_at_the_same_state(spec):
    robot = build_robot(spec)
    sims, controllers = _random(robot, 16, seed=5)
    fast, ref = (
        CEngine(2).rollout(robot, sims, controllers, 60),
        NumpyEngine(1).rollout(robot, sims, controllers, 60),
    )
    np.testing.assert_array_equal(fast.fell, ref.fell)
    assert (fast.fell >= 0).sum() >= 8
    np.testing.assert_allclose(fast.com, ref.com, atol=1e-9)
    np.testing.assert_allclose(fast.sensors, ref.sensors, atol=1e-9)
    np.testing.assert_array_equal(fast.unstable, ref.unstable)
    silent = np.zeros_like(controllers[:2])  # a silent network stands: bit for bit
    a = CEngine(1).rollout(robot, sims.take(slice(0, 2)), silent, 60)
    b = NumpyEngine(1).rollout(robot, sims.take(slice(0, 2)), silent, 60)
    np.testing.assert_array_equal(a.com, b.com)
    assert (a.fell == -1).all() and (b.fell == -1).all()


def test_exploration_never_selects_a_controller_that_falls_over_one_that_does_not(
    tiny_config,
):
    config = tiny_config(exploration={"population": 16, "generations": 3, "ensemble": 1})
    config = config.replace("robot", fall_height=0.97)
    robot = build_robot(config.robot)
    engine = make(ENGINE_NAMES[-1])
    found = explore(
        Problem.build(config, robot), engine, SimParams.default(robot), np.random.default_rng(2)
    )
    ranked = found.population_fitness
    falls = ranked < FALL_SCORE / 2
    assert falls.any() and not falls.all()  # both kinds in the final population
    assert not falls[: (~falls).sum()].any()  # every controller that stood ranks first
    check = engine.rollout(robot, SimParams.default(robot).tile(16), found.population, 60)
    np.testing.assert_array_equal(check.fell >= 0, falls)
    stood = ~falls
    distance = forward_distance(check.com, robot.forward)
    np.testing.assert_array_equal(ranked[stood], distance[stood])  # a walk scores its distance
    shares = ranked[falls] - FALL_SCORE  # a fall: how long it stood
    np.testing.assert_allclose(shares, check.fell[falls] / 60)


CONFIG = (
    "[run]\npasses = 3\nseed = 4\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 1\n"
    "steps = 60\nensemble = 1\n[estimation]\npopulation = 8\ngenerations = 2\n"
    "[robot]\n{rule}\n"
)
EVERY = "fall_height = 0.0\nmax_tilt = 1.0"  # a lean of a degree is a fall: every trial falls


def test_a_trial_that_falls_is_recorded_and_never_the_champion(tmp_path, capsys):
    out = tiny_run(tmp_path, CONFIG.format(rule=EVERY))
    rows = read_passes(out)
    assert all(r["target_fell"] >= 0 for r in rows)
    assert all(np.isnan(r["best_target_distance"]) and r["best_pass"] == 0 for r in rows)
    trial = Ledger(out).read(1)[0]
    assert trial.fell == rows[0]["target_fell"] and np.isnan(trial.walked)
    assert trial.distance == rows[0]["target_distance"]  # the distance up to the fall
    (tmp_path / "c.toml").write_text(CONFIG.format(rule=EVERY))
    assert (
        main(["run", "--out", str(tmp_path / "shown"), "--config", str(tmp_path / "c.toml")]) == 0
    )
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.lstrip().startswith("pass ")]
    assert len(lines) == 3 and all(" FELL at step " in ln for ln in lines)
    standing = tiny_run(tmp_path, CONFIG.format(rule="fall_height = 0.3"), "standing")
    assert all(r["target_fell"] == -1 for r in read_passes(standing))


def test_a_robot_program_reports_its_fall_and_bad_reports_are_refused():
    steps = 3
    doc = {"schema": "eea.recording/1", "sensors": [[0.0] * 8] * steps, "fell": 2}
    recording = parse_recording(doc, np.zeros(68), steps)
    assert recording.fell == 2 and recording_json(recording)["fell"] == 2
    assert parse_recording({**doc, "fell": None}, np.zeros(68), steps).fell == -1
    for bad in (4, -2, 1.5, True, "2"):
        with pytest.raises(TrialError, match=r"recording fell must be a whole number in \[0, 3\]"):
            parse_recording({**doc, "fell": bad}, np.zeros(68), steps)


def test_the_ledger_keeps_a_fall(tmp_path):
    ledger = Ledger(tmp_path)
    recording = Recording(np.zeros(68), np.zeros((5, 8)), np.zeros((6, 3)), fell=3)
    ledger.write(1, recording, 5)
    assert ledger.read(1)[0].fell == 3
    ledger.write(2, Recording(np.zeros(68), np.zeros((5, 8)), np.zeros((6, 3))), 5)
    assert ledger.read(2)[0].fell == -1 and json.dumps(ledger.read(2)[1]) == "5"


@pytest.mark.parametrize(
    ("robot", "message"),
    [
        ("fall_height = 1.5\n", r"config \[robot\] fall_height must be in \[0, 1\], got 1.5"),
        ("max_tilt = -1\n", r"config \[robot\] max_tilt must be in \[0, 180\], got -1"),
    ],
)
def test_bad_health_settings_are_refused_in_one_line(tmp_path, capsys, robot, message):
    err = refused_config(tmp_path, capsys, "[robot]\n" + robot)
    assert pytest.importorskip("re").search(message, err)
