"""Instability is data, not a crash: worst fitness, counted, reported, the run goes on."""

from __future__ import annotations

import numpy as np

from eea.cli import main
from eea.config import from_dict
from eea.cycle.exploration import explore
from eea.cycle.problem import Problem
from eea.robot.build import build_robot
from eea.robot.simparams import SimParams
from eea.robot.spec import RobotSpec
from eea.rollout import make_engine
from eea.runs.store import read_passes
from tests.conftest import ENGINE_NAMES

# Servos 13 times stiffer than eea 0.1's (25 times the default), with that version's
# torque limit, at a 0.01 s step: many random controllers blow up.
UNSTABLE = {"kp": 2000.0, "max_torque": 60.0, "fall_height": 0.0, "max_tilt": 180.0}
# (the health rule off: such robots fall before their physics blows up)


def test_unstable_rollouts_are_flagged_by_every_engine():
    robot = build_robot(RobotSpec(**UNSTABLE))
    rng = np.random.default_rng(0)
    params = SimParams.default(robot, 20)
    controllers = rng.uniform(-1, 1, (20, 68))
    for name in ENGINE_NAMES:  # the compiled engine where it was built
        result = make_engine(name, 2).rollout(robot, params, controllers, 100)
        assert 0 < result.unstable.sum() < 20
        assert np.isfinite(result.com).all()  # MuJoCo reset them: finite, but not meaningful


def test_unstable_controllers_get_the_worst_fitness(tmp_path):
    config = from_dict(
        {"exploration": {"population": 20, "generations": 2, "steps": 100}, "robot": UNSTABLE}
    )
    robot = build_robot(config.robot)
    engine = make_engine("auto", 1)
    result = explore(
        Problem.build(config, robot), engine, SimParams.default(robot), np.random.default_rng(1)
    )
    assert result.unstable > 0
    assert np.isfinite(result.fitness)  # the best is a stable controller
    check = engine.rollout(robot, SimParams.default(robot), result.genome[None], 100)
    assert not check.unstable[0]


def test_a_run_with_unstable_physics_goes_on_and_reports_it(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[run]\npasses = 2\nthreads = 1\n[exploration]\npopulation = 10\ngenerations = 2\n"
        "steps = 100\n[estimation]\npopulation = 10\ngenerations = 2\n[robot]\n"
        + "".join(f"{k} = {v!r}\n" for k, v in UNSTABLE.items())
    )
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(cfg), "--quiet"]) == 0
    rows = read_passes(out)
    assert len(rows) == 2
    assert sum(r["unstable_exploration"] for r in rows) > 0
    assert capsys.readouterr().out == ""  # MuJoCo's own warnings stay quiet
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
