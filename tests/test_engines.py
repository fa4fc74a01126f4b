"""The compiled engine against the NumPy reference, its determinism, and the fallback."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

import eea.rollout as rollout
from eea.robot.build import build_robot
from eea.robot.controller import PAPER
from eea.robot.simparams import SimParams
from eea.robot.spec import RobotSpec
from eea.rollout import CEngine, NumpyEngine, c_engine, load_error, make_engine

needs_c = pytest.mark.skipif(bool(load_error()), reason=load_error() or "compiled engine")


def random_batch(robot, seed, n):
    rng = np.random.default_rng(seed)
    masses = robot.default_masses + rng.uniform(0, 3, (n, 9))
    return SimParams(masses, rng.integers(0, 21, (n, 8))), rng.uniform(-1, 1, (n, PAPER.weights))


@pytest.mark.skipif(
    bool(load_error()) and not os.environ.get("EEA_REQUIRE_C"),
    reason=f"{load_error()} (no C compiler?); set EEA_REQUIRE_C=1 to make this a failure",
)
def test_the_compiled_engine_is_built():
    # The normal install builds it; CI (.ci/run sets EEA_REQUIRE_C) fails loudly if the
    # build silently broke, while a machine without a compiler skips the C tests.
    assert load_error() == ""


@needs_c
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_engine_agrees_with_the_reference(robot, seed):
    params, controllers = random_batch(robot, seed, 24)
    ref = NumpyEngine(1).rollout(robot, params, controllers, 50)
    fast = CEngine(1).rollout(robot, params, controllers, 50)
    # Same network arithmetic; only tanh may differ in its last bit between libm and NumPy.
    np.testing.assert_allclose(fast.sensors, ref.sensors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.motors, ref.motors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.com, ref.com, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(fast.sensors[:, :, :4], ref.sensors[:, :, :4])  # touch
    np.testing.assert_array_equal(fast.unstable, ref.unstable)


@needs_c
def test_compiled_engine_matches_the_default_model_exactly_without_the_network(robot):
    # With all weights 0 the network is exact (tanh(0) = 0): physics alone must be bitwise.
    params, _ = random_batch(robot, 5, 6)
    zero = np.zeros((6, PAPER.weights))
    ref = NumpyEngine(1).rollout(robot, params, zero, 100)
    fast = CEngine(2).rollout(robot, params, zero, 100)
    np.testing.assert_array_equal(fast.sensors, ref.sensors)
    np.testing.assert_array_equal(fast.com, ref.com)


@needs_c
def test_compiled_engine_is_bit_identical_across_threads_and_batches(robot):
    params, controllers = random_batch(robot, 3, 30)
    one = CEngine(1).rollout(robot, params, controllers, 120)
    two = CEngine(2).rollout(robot, params, controllers, 120)
    many = CEngine(7).rollout(robot, params, controllers, 120)
    order = np.array([29, 3, 17, 3, 0])
    part = CEngine(2).rollout(
        robot, SimParams(params.masses[order], params.lags[order]), controllers[order], 120
    )
    for other in (two, many):
        np.testing.assert_array_equal(one.sensors, other.sensors)
        np.testing.assert_array_equal(one.com, other.com)
        np.testing.assert_array_equal(one.motors, other.motors)
    np.testing.assert_array_equal(part.sensors, one.sensors[order])
    np.testing.assert_array_equal(part.com, one.com[order])


@needs_c
def test_each_rollout_of_a_shared_simulator_starts_afresh(robot):
    # Rollouts that share a simulator reuse one model and one mjData, restored to the start
    # state between them (not reset in full): each must equal the same rollout run alone,
    # and an unstable one (feather-light legs under random commands) must not leave its
    # warnings to the next (silent commands: stable). The health rule off: those legs
    # would fall before they warn.
    robot = build_robot(RobotSpec(fall_height=0.0, max_tilt=180.0))
    rng = np.random.default_rng(9)
    light = robot.default_masses * rng.uniform(0.003, 0.01, (3, 9))
    params = SimParams(np.repeat(light, 6, axis=0), np.repeat(rng.integers(0, 6, (3, 8)), 6, 0))
    controllers = rng.uniform(-1, 1, (18, PAPER.weights))
    controllers[::2] = 0.0
    for threads in (1, 2):
        batch = CEngine(threads).rollout(robot, params, controllers, 150)
        np.testing.assert_array_equal(batch.unstable, np.arange(18) % 2 == 1)
        for i in range(18):
            alone = CEngine(1).rollout(robot, params.take(i), controllers[i : i + 1], 150)
            np.testing.assert_array_equal(batch.sensors[i], alone.sensors[0])
            np.testing.assert_array_equal(batch.com[i], alone.com[0])
            np.testing.assert_array_equal(batch.unstable[i], alone.unstable[0])


@needs_c
def test_empty_and_single_batches(robot):
    params, controllers = random_batch(robot, 4, 1)
    out = CEngine(4).rollout(robot, params, controllers, 10)
    assert out.sensors.shape == (1, 10, 8) and out.com.shape == (1, 11, 3)
    empty = CEngine(2).rollout(
        robot, SimParams(np.zeros((0, 9)), np.zeros((0, 8))), np.zeros((0, 68)), 10
    )
    assert empty.sensors.shape == (0, 10, 8)


def test_wrong_controller_count_is_refused(robot, engine):
    params, controllers = random_batch(robot, 0, 3)
    with pytest.raises(ValueError, match="controllers"):
        engine.rollout(robot, params, controllers[:2], 10)


def test_fallback_to_numpy_says_so_once(monkeypatch):
    monkeypatch.setattr(c_engine, "library_path", lambda: None)
    c_engine._load.cache_clear()
    monkeypatch.setattr(rollout, "_fallback_warned", False)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            first = make_engine("auto", 1)
            second = make_engine("auto", 1)
        assert isinstance(first, NumpyEngine) and isinstance(second, NumpyEngine)
        assert len(caught) == 1
        assert "not built" in str(caught[0].message) and "NumPy engine" in str(caught[0].message)
        with pytest.raises(RuntimeError, match="not built"):
            make_engine("c", 1)
    finally:
        c_engine._load.cache_clear()


def test_engine_names():
    assert isinstance(make_engine("numpy", 1), NumpyEngine)
    with pytest.raises(ValueError, match="engine must be one of"):
        make_engine("gpu")


@needs_c
@pytest.mark.parametrize(
    ("what", "change"),
    [
        ("wiring", {"in_adr": [0, 1, 2, 10_000, 7, 8, 9, 10]}),  # a sensor the model lacks
        ("wiring", {"in_adr": [0, 1, 2, 3, -1, 8, 9, 10]}),  # a joint address before the first
        ("wiring", {"in_sensor": [0, 1, 2, 3, 4, 5, 6, 8]}),  # a lag that does not exist
        ("wiring", {"act_id": [0, 1, 2, 3, 4, 5, 6, 8]}),  # an actuator the model lacks
        ("wiring", {"root": 0}),  # the world is not a robot
        ("writes", {"index": [1, 2, 3, 4, 5, 6, 7, 8, -1]}),  # NumPy reads -1 as the last body
        ("writes", {"code": [0] * 8 + [99]}),  # an unknown field kind
    ],
)
def test_compiled_engine_refuses_a_job_that_does_not_fit_the_model(what, change):
    import dataclasses

    from eea.robot.build import build_robot

    bad = build_robot()  # a stale or foreign robot: its tables no longer fit its model
    default = SimParams.default(bad)
    bad.health  # noqa: B018 - resolved on the true wiring: the job's tables are what is stale
    if what == "wiring":
        values = {
            k: np.array(v, dtype=np.int32) if isinstance(v, list) else v for k, v in change.items()
        }
        bad.__dict__["wiring"] = dataclasses.replace(bad.wiring, **values)
    else:
        writes = bad.writes(bad.mass_fields)
        values = {k: np.array(v, dtype=np.int32) for k, v in change.items()}
        bad.__dict__["_writes"][bad.mass_fields] = dataclasses.replace(writes, **values)
    with pytest.raises(ValueError, match="does not fit the robot's model"):
        CEngine(1).rollout(bad, default, np.zeros((1, PAPER.weights)), 5)


@needs_c
def test_a_stuck_sensor_holds_in_both_engines(robot):
    # A damaged robot's stuck foot (Robot.stuck): both engines deliver its value at every
    # step, after the lag, to the network and the recording; the other inputs are as they
    # are in the intact robot until the stuck reading changes the gait.
    params, controllers = random_batch(robot, 6, 8)
    stuck = robot.with_stuck((("T2", 1.0), ("A3", -0.25)))
    assert stuck.model is robot.model and robot.held is None  # shared, not compiled again
    intact = CEngine(1).rollout(robot, params, controllers, 60)
    ref = NumpyEngine(1).rollout(stuck, params, controllers, 60)
    fast = CEngine(2).rollout(stuck, params, controllers, 60)
    t2, a3 = (robot.wiring.sensor_names.index(n) for n in ("T2", "A3"))
    for out in (ref, fast):
        assert (out.sensors[:, :, t2] == 1.0).all() and (out.sensors[:, :, a3] == -0.25).all()
    np.testing.assert_array_equal(fast.sensors[:, :, :4], ref.sensors[:, :, :4])
    np.testing.assert_allclose(fast.com, ref.com, rtol=0, atol=1e-9)
    assert not np.allclose(fast.com[:, -1], intact.com[:, -1], atol=1e-3)  # the gait changed
    with pytest.raises(ValueError, match="sensor 'T9' is not read by the network"):
        lost = robot.with_stuck((("T9", 1.0),))
        NumpyEngine(1).rollout(lost, params, controllers, 5)
