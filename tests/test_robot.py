"""The quadruped stands, starts on its feet, and stays finite under random controllers."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from eea.robot.build import build_robot
from eea.robot.controller import PAPER
from eea.robot.quadruped import BODY_NAMES, MOTOR_NAMES, robot_mjcf
from eea.robot.simparams import SimParams
from eea.robot.spec import RobotSpec


def test_model_matches_table_1(robot):
    m = robot.model
    assert robot.body_ids.shape == (9,)
    np.testing.assert_array_equal(m.body_mass[robot.body_ids], [5.0] + [1.0] * 8)
    assert m.nu == 8 and m.njnt == 9  # free joint + 8 hinges
    for name in MOTOR_NAMES:
        joint = m.joint(name)
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(joint.range, [-math.pi / 4, math.pi / 4])
    assert [m.body(i).name for i in robot.body_ids] == list(BODY_NAMES)


def test_hinge_axes_are_horizontal_and_perpendicular_to_the_leg(robot):
    m = robot.model
    for leg in ("front", "back", "left", "right"):
        leg_dir = m.body(f"lower_{leg}").pos / np.linalg.norm(m.body(f"lower_{leg}").pos)
        for joint in (f"hip_{leg}", f"knee_{leg}"):
            axis = m.joint(joint).axis
            assert axis[2] == 0.0
            assert abs(np.dot(axis, leg_dir)) < 1e-12


def test_stands_still_with_zero_commands(robot, engine):
    zero = np.zeros((1, PAPER.weights))  # all weights 0: every motor neuron outputs tanh(0) = 0
    result = engine.rollout(robot, SimParams.default(robot), zero, 1000)
    com = result.com[0]
    assert np.abs(com - com[0]).max() < 1e-4  # at rest from the first step: no drift, no fall
    assert (result.sensors[0, :, :4] == 1.0).all()  # feet on the ground all the time
    assert not result.unstable[0]


def test_starts_standing_at_rest(robot):
    data = mujoco.MjData(robot.model)
    mujoco.mj_resetDataKeyframe(robot.model, data, robot.stand_key)
    mujoco.mj_forward(robot.model, data)
    assert data.ncon >= 4
    assert (data.sensordata[robot.touch_adr] > 0).all()  # every foot carries load at step 0
    settled = data.qpos[2]
    nominal = robot.spec.lower_length + robot.spec.leg_radius
    assert 0 < nominal - settled < 0.02  # sagged under its weight, not dropped from the air
    assert np.abs(data.qacc).max() < 1e-2  # at rest: nothing accelerates


def test_random_controllers_stay_finite_without_warnings(robot, engine):
    rng = np.random.default_rng(0)
    controllers = rng.uniform(-1, 1, (100, PAPER.weights))
    result = engine.rollout(robot, SimParams.default(robot, 100), controllers, 1000)
    assert np.isfinite(result.com).all() and np.isfinite(result.sensors).all()
    assert not result.unstable.any()
    assert (np.abs(result.sensors[:, :, 4:]) <= 1.0).all()  # angle sensors saturate
    assert set(np.unique(result.sensors[:, :, :4])) <= {0.0, 1.0}  # touch is binary


def test_heaviest_prior_simulator_stays_finite(robot, engine):
    rng = np.random.default_rng(1)
    params = SimParams(np.tile(robot.default_masses + 3.0, (20, 1)), np.full((20, 8), 20))
    result = engine.rollout(robot, params, rng.uniform(-1, 1, (20, PAPER.weights)), 1000)
    assert not result.unstable.any()


def test_mjcf_depends_on_spec():
    text = robot_mjcf(RobotSpec(kp=99.0))
    assert 'kp="99.0"' in text
    model = build_robot(RobotSpec(torso_mass=7.0)).model
    assert model.body("torso").mass[0] == 7.0
