"""Targets that differ where no unknown can say: [[target.model]] changes the target's physics."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cli import main
from eea.config import Config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget, parse_target, read_truth

CHANGED = {
    "model": [
        {"kind": "joint_armature", "joint": "*", "value": 0.02},
        {"kind": "joint_frictionloss", "joint": ["hip_front", "hip_back"], "value": 0.3},
        {"kind": "geom_solref", "geom": "*", "value": [0.04, 1.0]},
        {"kind": "servo_kp", "actuator": "knee_*", "value": 68.0},
    ],
    "masses": [6.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    "lags": [0] * 8,
}


def test_the_target_is_a_robot_of_its_own_with_exactly_the_changes_named():
    problem = Problem.build(Config())
    spec = parse_target({"target": CHANGED}, "t")
    real, model = spec.robot_of(problem.robot), problem.robot.model
    changed = real.model
    assert (changed.dof_armature[6:] == 0.02).all() and (model.dof_armature == 0).all()
    hips = [changed.joint(n).dofadr[0] for n in ("hip_front", "hip_back")]
    assert (changed.dof_frictionloss[hips] == 0.3).all() and changed.dof_frictionloss.sum() == 0.6
    np.testing.assert_array_equal(changed.geom_solref, [[0.04, 1.0]] * model.ngeom)
    knees = [changed.actuator(f"knee_{leg}").id for leg in ("front", "back", "left", "right")]
    assert (changed.actuator_gainprm[knees, 0] == 68.0).all()
    assert (changed.actuator_biasprm[knees, 1] == -68.0).all()
    hip = changed.actuator("hip_front").id
    assert changed.actuator_gainprm[hip, 0] == model.actuator_gainprm[hip, 0] == 80.0
    assert real.wiring.sensor_names == problem.robot.wiring.sensor_names
    # the same controller walks otherwise on it than on the robot with the same masses
    engine = make_engine("auto", 1)
    controller = np.random.default_rng(0).uniform(-1, 1, (1, problem.robot.shape.weights))
    target = SimulatedTarget(problem.robot, spec, engine).trial(controller[0], 200)
    plain = engine.rollout(problem.robot, spec.simulator(problem.robot), controller, 200)
    assert not np.allclose(target.com, plain.com[0])
    again = parse_target({"target": CHANGED}, "t2")  # deterministic
    np.testing.assert_array_equal(
        SimulatedTarget(problem.robot, again, engine).trial(controller[0], 200).com, target.com
    )


def test_the_changes_survive_truth_toml(tmp_path):
    spec = parse_target({"target": CHANGED}, "t")
    (tmp_path / "truth.toml").write_text(spec.to_toml())
    back = read_truth(tmp_path)
    assert back.changes == spec.changes


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"kind": "joint_armour", "joint": "*", "value": 1}, "kind must be one of joint_armature"),
        (
            {"kind": "geom_solref", "geom": "*", "value": 0.04},
            r"value must be a list of 2 numbers \(contact softness",
        ),
        ({"kind": "joint_armature", "joint": "*", "value": -1}, "value must be >= 0"),
        ({"kind": "servo_kp", "actuator": "hip_*", "value": 0}, "value must be > 0"),
        (
            {"kind": "joint_armature", "body": "torso", "value": 1},
            "unknown key 'body'; allowed: kind, joint, value",
        ),
        (
            {"kind": "joint_armature", "joint": "elbow", "value": 1},
            r"no joint 'elbow' in the robot's model \(its: hip_front",
        ),
    ],
)
def test_bad_changes_are_refused_in_one_line(tmp_path, capsys, table, message):
    import json

    body = "".join(f"{k} = {json.dumps(v)}\n" for k, v in table.items())
    (tmp_path / "t.toml").write_text("[[target.model]]\n" + body)
    assert main(["run", "--out", str(tmp_path / "r"), "--target", str(tmp_path / "t.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message.split("(")[0].replace("\\", "") in err.replace("\\", "")
    assert not (tmp_path / "r").exists()


def test_the_oracle_explores_in_the_target_itself(tmp_path):
    from eea.study.baselines import run_baselines

    config = Config().replace("exploration", population=6, generations=1, steps=40)
    config = config.replace("baselines", best_of=1, no_estimation_trials=1, target_generations=1)
    problem = Problem.build(config.replace("run", threads=1))
    spec = parse_target({"target": CHANGED}, "t")
    engine = make_engine("auto", 1)
    real = spec.robot_of(problem.robot)
    out = run_baselines(
        problem,
        engine,
        lambda: SimulatedTarget(problem.robot, spec, engine),
        0.0,
        truth=spec.simulator(real),
        truth_robot=real,
    )
    # its one exploration's simulated distance is the target's walk of its controller
    assert out["oracle"]["sim_distances"][0] == pytest.approx(out["oracle"]["target_distances"][0])
