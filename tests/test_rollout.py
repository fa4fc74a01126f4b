"""Batched rollouts: the sensor convention, lags, centre of mass, determinism."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from eea.cycle.metrics import forward_distance
from eea.robot.controller import PAPER, network_step, unpack
from eea.robot.quadruped import ANGLE_SCALE
from eea.robot.simparams import SimParams, apply_to_model
from eea.rollout import NumpyEngine, apply_lags


def reference_rollout(robot, masses, lags, genome, steps):
    """The sensor convention of eea.rollout, written out for one MjData."""
    model = apply_to_model(robot, masses)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, robot.stand_key)
    mujoco.mj_forward(model, data)
    w = unpack(genome[None])
    raw = np.zeros((steps, 8))
    delivered = np.zeros((steps, 8))
    com = [data.subtree_com[robot.body_ids[0]].copy()]
    h = np.zeros((1, 3))
    for t in range(steps):
        raw[t, :4] = data.sensordata[robot.touch_adr] > 0  # computed during the last step
        raw[t, 4:] = np.clip(data.qpos[robot.hip_qpos] / ANGLE_SCALE, -1, 1)  # current state
        for j in range(8):
            delivered[t, j] = raw[t - lags[j], j] if t >= lags[j] else 0.0
        h, m = network_step(w, delivered[t][None], h)
        data.ctrl[:] = m[0] * ANGLE_SCALE
        mujoco.mj_step(model, data)
        if t > 0:
            com.append(data.subtree_com[robot.body_ids[0]].copy())  # state before the step
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    com.append(data.subtree_com[robot.body_ids[0]].copy())
    return delivered, np.array(com)


def random_batch(robot, rng, n):
    masses = robot.default_masses + rng.uniform(0, 3, (n, 9))
    lags = rng.integers(0, 21, (n, 8))
    return SimParams(masses, lags), rng.uniform(-1, 1, (n, PAPER.weights))


def test_engine_matches_a_plain_mujoco_loop(robot, engine, rng):
    params, controllers = random_batch(robot, rng, 3)
    result = engine.rollout(robot, params, controllers, 60)
    # The reference runs NumPy's tanh; the compiled engine's libm tanh may differ in its
    # last bit, so only the NumPy engine must match bit for bit.
    tol = 0.0 if engine.name == "numpy" else 1e-9
    for b in range(3):
        sensors, com = reference_rollout(
            robot, params.masses[b], params.lags[b], controllers[b], 60
        )
        np.testing.assert_allclose(result.sensors[b], sensors, rtol=0, atol=tol)
        np.testing.assert_allclose(result.com[b], com, rtol=0, atol=max(tol, 1e-12))
    assert result.com.shape == (3, 61, 3) and result.sensors.shape == (3, 60, 8)


def test_step_zero_sees_the_standing_robot(robot, engine, rng):
    params, controllers = random_batch(robot, rng, 4)
    params = SimParams(params.masses, np.zeros((4, 8), np.int64))
    result = engine.rollout(robot, params, controllers, 5)
    np.testing.assert_array_equal(result.sensors[:, 0, :4], 1.0)  # all feet touch at t = 0
    stand = robot.model.key("stand").qpos[robot.hip_qpos] / ANGLE_SCALE
    np.testing.assert_array_equal(result.sensors[:, 0, 4:], np.tile(stand, (4, 1)))
    # hips start near 0, sagging under the legs' weight: a servo at rest holds torque
    # kp * angle, so the sag is load / kp (about 4.7 N m / 80 N m/rad = 0.059 rad here)
    sag = np.abs(stand * ANGLE_SCALE)
    assert np.allclose(sag, sag[0]) and 0.01 < sag[0] * robot.spec.kp < 10.0
    assert np.abs(stand).max() < 0.1


@given(st.integers(0, 12), st.integers(1, 30), st.integers(0, 3))
@settings(max_examples=50, deadline=None)
def test_a_lag_of_l_delivers_l_zeros_then_the_shifted_series(lag, steps, seed):
    raw = np.random.default_rng(seed).uniform(0.1, 1, (2, steps, 8))
    lags = np.full((2, 8), lag)
    out = apply_lags(raw, lags)
    k = min(lag, steps)
    np.testing.assert_array_equal(out[:, :k], 0.0)
    np.testing.assert_array_equal(out[:, k:], raw[:, : steps - k])


def test_engine_lags_shift_what_an_open_loop_controller_senses(robot, engine, rng):
    # A controller with no sensor weights moves the same whatever it senses, so the
    # delivered series with lags must be the lag-free series shifted by each lag.
    controllers = rng.uniform(-1, 1, (2, PAPER.weights))
    controllers[:, :24] = 0.0  # W_in = 0
    lags = np.array([[15, 7, 19, 4, 10, 5, 18, 16], [0, 1, 2, 3, 20, 0, 1, 9]])
    masses = np.tile(robot.default_masses, (2, 1))
    free = engine.rollout(robot, SimParams(masses, np.zeros_like(lags)), controllers, 80)
    lagged = engine.rollout(robot, SimParams(masses, lags), controllers, 80)
    np.testing.assert_array_equal(lagged.sensors, apply_lags(free.sensors, lags))
    np.testing.assert_array_equal(lagged.com, free.com)
    assert np.abs(free.sensors[:, :, 4:]).max() > 0.1  # the legs did move


def test_deterministic_across_runs_batch_composition_and_threads(robot, rng):
    params, controllers = random_batch(robot, rng, 6)
    one = NumpyEngine(threads=1).rollout(robot, params, controllers, 150)
    again = NumpyEngine(threads=1).rollout(robot, params, controllers, 150)
    two = NumpyEngine(threads=2).rollout(robot, params, controllers, 150)
    sub = SimParams(params.masses[[4, 1]], params.lags[[4, 1]])
    part = NumpyEngine(threads=2).rollout(robot, sub, controllers[[4, 1]], 150)
    for other in (again, two):
        np.testing.assert_array_equal(one.sensors, other.sensors)
        np.testing.assert_array_equal(one.com, other.com)
    np.testing.assert_array_equal(part.sensors, one.sensors[[4, 1]])
    np.testing.assert_array_equal(part.com, one.com[[4, 1]])


def test_centre_of_mass_is_mass_weighted(robot, engine):
    still = np.zeros((2, PAPER.weights))
    masses = np.tile(robot.default_masses, (2, 1))
    masses[1, 5] += 3.0  # body 6: the front lower leg, at x = 0.2 + 0.25 = 0.45 m
    result = engine.rollout(robot, SimParams(masses, np.zeros((2, 8))), still, 200)
    np.testing.assert_allclose(result.com[0, -1, :2], 0.0, atol=1e-6)  # symmetric robot
    expected = 3.0 * 0.45 / masses[1].sum()
    np.testing.assert_allclose(result.com[1, -1, 0], expected, rtol=0.05)
    assert abs(result.com[1, -1, 1]) < 1e-6


def test_forward_distance_is_last_minus_first():
    com = np.zeros((2, 5, 3))
    com[0, :, 0] = [1.0, 2.0, 0.0, 5.0, 4.5]
    com[1, :, 0] = [-1.0, 0, 0, 0, -3.0]
    np.testing.assert_array_equal(forward_distance(com), [3.5, -2.0])
