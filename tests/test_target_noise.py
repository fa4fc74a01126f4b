"""Noisy simulated targets: each term changes what it names, the same trial the same noise."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from eea.errors import ConfigError
from eea.robot.controller import unpack
from eea.robot.wiring import IN_TOUCH
from eea.rollout import NumpyEngine
from eea.runs.ledger import Ledger, LedgeredTarget
from eea.runs.target_noise import draw_noise, subtree_dofs
from eea.runs.targets import SimulatedTarget, load_target, parse_target
from tests.helpers import eea

STEPS = 150
TABLE1 = {
    "masses": [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4],
    "lags": [15, 7, 19, 4, 10, 5, 18, 16],
}


def _target(robot, engine, **noise):
    return SimulatedTarget(robot, parse_target({"target": {**TABLE1, "noise": noise}}, "t"), engine)


def _controller(robot, rng, deaf: bool = False) -> np.ndarray:
    """A random controller; ``deaf``: its inputs' weights zero, so it ignores its sensors."""
    c = rng.uniform(-1, 1, robot.shape.weights)
    if deaf:
        a, b, _ = robot.shape.offsets()["W_in"]
        c[a:b] = 0.0
        assert not unpack(c[None], robot.shape).W_in.any()
    return c


def _clean(robot, target, controller, trial: int = 1):
    """The same trial without noise on the NumPy engine (the noisy target's engine)."""
    params, _, _ = draw_noise(target.spec.noise, robot, target._params, trial, STEPS)
    return NumpyEngine(1).rollout(robot, params, controller[None], STEPS)


def test_noise_off_is_the_noise_free_target_bit_for_bit(robot, engine, rng):
    c = _controller(robot, rng)
    plain = SimulatedTarget(robot, load_target("paper"), engine).trial(c, STEPS)
    zero = _target(robot, engine, seed=3, sensor_sd=0.0, touch_flip=0.0, actuator_sd=0.0)
    assert zero.spec.noise is not None and not zero.spec.noise.active
    off = zero.trial(c, STEPS)
    np.testing.assert_array_equal(off.sensors, plain.sensors)
    np.testing.assert_array_equal(off.com, plain.com)


def test_sensor_noise_changes_the_sensors_by_its_sd_and_leaves_the_com_path(robot, rng):
    c = _controller(robot, rng, deaf=True)
    target = _target(robot, None, sensor_sd=0.02)
    noisy = target.trial(c, STEPS)
    clean = _clean(robot, target, c)
    np.testing.assert_array_equal(noisy.com, clean.com[0])  # the physics is untouched
    touch = robot.wiring.in_kind == IN_TOUCH
    np.testing.assert_array_equal(noisy.sensors[:, touch], clean.sensors[0][:, touch])
    diff = (noisy.sensors - clean.sensors[0])[:, ~touch]
    inside = np.abs(clean.sensors[0][:, ~touch]) < 0.9  # away from the clipping
    assert abs(diff[inside].std() / 0.02 - 1) < 0.1 and abs(diff[inside].mean()) < 0.003


def test_touch_flips_flip_touch_samples_only_at_their_rate(robot, rng):
    c = _controller(robot, rng, deaf=True)
    target = _target(robot, None, touch_flip=0.05)
    noisy = target.trial(c, STEPS)
    clean = _clean(robot, target, c)
    np.testing.assert_array_equal(noisy.com, clean.com[0])
    touch = robot.wiring.in_kind == IN_TOUCH
    np.testing.assert_array_equal(noisy.sensors[:, ~touch], clean.sensors[0][:, ~touch])
    flipped = noisy.sensors[:, touch] != clean.sensors[0][:, touch]
    np.testing.assert_array_equal(
        noisy.sensors[:, touch][flipped], 1 - clean.sensors[0][:, touch][flipped]
    )
    assert 0.02 < flipped.mean() < 0.08  # 600 samples at 5%


def test_start_jitter_moves_the_start_by_its_sd_on_the_robots_dofs(robot):
    target = _target(robot, None, start_qpos_sd=0.002)
    key = robot.model.key_qpos[robot.stand_key]
    draws = []
    for k in range(1, 401):
        start = draw_noise(target.spec.noise, robot, target._params, k, 1)[1]
        dq = np.zeros(robot.model.nv)
        mujoco.mj_differentiatePos(robot.model, dq, 1.0, key, start)
        draws.append(dq)
    draws = np.array(draws)
    dofs = subtree_dofs(robot)
    assert dofs.all()  # the quadruped: every dof belongs to its torso's subtree
    assert abs(draws.std() / 0.002 - 1) < 0.05 and abs(draws.mean()) < 1e-4
    # The rollout starts from the jittered pose: its first centre of mass moves by about that.
    plain = NumpyEngine(1).rollout(robot, target._params, np.zeros((1, robot.shape.weights)), 1)
    com0 = []
    for k in range(1, 41):
        target.trials = k - 1
        com0.append(target.trial(np.zeros(robot.shape.weights), 1).com[0])
    moved = np.array(com0) - plain.com[0, 0]
    assert 0.0005 < moved[:, 0].std() < 0.004  # x of the centre of mass, metres


def test_a_free_joint_stays_a_pose(robot):
    """Jitter through mj_integratePos keeps the root's quaternion a unit quaternion."""
    target = _target(robot, None, start_qpos_sd=0.05)
    _, q, _ = draw_noise(target.spec.noise, robot, target._params, 1, 1)
    free = int(np.flatnonzero(robot.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
    adr = robot.model.jnt_qposadr[free]
    assert abs(np.linalg.norm(q[adr + 3 : adr + 7]) - 1) < 1e-12


def test_actuator_noise_moves_the_robot_not_the_start(robot, rng):
    c = _controller(robot, rng)
    target = _target(robot, None, actuator_sd=0.05)
    noisy = target.trial(c, STEPS)
    clean = _clean(robot, target, c)
    np.testing.assert_array_equal(noisy.sensors[0], clean.sensors[0][0])  # before any command
    assert not np.array_equal(noisy.com, clean.com[0])
    _, _, perturb = draw_noise(target.spec.noise, robot, target._params, 1, 2000)
    assert abs(perturb.motor_add.std() / 0.1 - 1) < 0.05  # 5% of a width of 2


def test_a_redrawn_parameter_varies_around_the_targets_value(robot):
    spec = parse_target(
        {
            "target": {
                **TABLE1,
                "noise": {
                    "parameters": [
                        {"kind": "geom_friction", "geom": "*", "sd": 0.05},
                        {"kind": "sensor_lag", "sensor": "T1", "sd": 1.0},
                    ]
                },
            }
        },
        "t",
    )
    base = spec.simulator(robot)
    drawn = [draw_noise(spec.noise, robot, base, k, 1)[0] for k in range(1, 301)]
    friction = np.array([d.values[0, -1] for d in drawn])
    assert drawn[0].fields[-1].kind == "geom_friction"
    assert abs(friction.mean() - 1.0) < 0.01 and abs(friction.std() / 0.05 - 1) < 0.12
    lags = np.array([d.lags[0, 0] for d in drawn])
    assert set(lags) > {14, 15, 16} and abs(lags.mean() - 15) < 0.2
    np.testing.assert_array_equal(
        np.array([d.lags[0, 1:] for d in drawn]), np.tile(base.lags[0, 1:], (300, 1))
    )
    np.testing.assert_array_equal(drawn[0].values[0, :-1], base.values[0])  # masses as they were


NOISY = {"seed": 4, "sensor_sd": 0.02, "touch_flip": 0.01, "start_qpos_sd": 0.002}


def test_the_same_trial_gives_the_same_noise_after_a_resume(robot, rng, tmp_path):
    controllers = [_controller(robot, rng) for _ in range(3)]
    straight = LedgeredTarget(_target(robot, None, **NOISY), Ledger(tmp_path / "a"))
    (tmp_path / "a").mkdir()
    whole = [straight.trial(c, STEPS) for c in controllers]
    assert not np.array_equal(
        whole[0].sensors,
        _target(robot, None, **{**NOISY, "seed": 5}).trial(controllers[0], STEPS).sensors,
    )
    (tmp_path / "b").mkdir()
    first = LedgeredTarget(_target(robot, None, **NOISY), Ledger(tmp_path / "b"))
    for c in controllers[:2]:
        first.trial(c, STEPS)
    resumed = LedgeredTarget(_target(robot, None, **NOISY), Ledger(tmp_path / "b"), used=2)
    third = resumed.trial(controllers[2], STEPS)  # a fresh target object, trial 3
    np.testing.assert_array_equal(third.sensors, whole[2].sensors)
    np.testing.assert_array_equal(third.com, whole[2].com)
    assert not np.array_equal(
        whole[1].sensors, _target(robot, None, **NOISY).trial(controllers[1], STEPS).sensors
    )


def test_eea_target_draws_the_requests_trial(robot, rng, tmp_path):
    from eea.runs.target_program import make_request

    path = tmp_path / "noisy.toml"
    path.write_text(parse_target({"target": {**TABLE1, "noise": NOISY}}, "t").to_toml())
    again = load_target(str(path))
    assert again.noise == parse_target({"target": {**TABLE1, "noise": NOISY}}, "t").noise
    c = _controller(robot, rng)
    inside = SimulatedTarget(robot, again, None)
    inside.trials = 2
    expected = inside.trial(c, STEPS)
    done = eea("target", "--target", str(path), stdin=json.dumps(make_request(c, STEPS, 3)))
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(np.array(json.loads(done.stdout)["sensors"]), expected.sensors)


@pytest.mark.parametrize(
    ("noise", "message"),
    [
        (
            {"sensor_sd": -0.1},
            "[target.noise] sensor_sd must be a finite number in [0, 2], got -0.1",
        ),
        ({"touch_flip": 1.5}, "[target.noise] touch_flip must be a finite number in [0, 1]"),
        ({"start_qpos": 0.1}, "[target.noise] has an unknown key 'start_qpos'; allowed: seed"),
        ({"seed": -1}, "[target.noise] seed must be a whole number >= 0"),
        ({"sensor_sd": {"touch": 0.1}}, "sensor_sd has an unknown sensor kind 'touch'"),
        ({"sensor_sd": {"jointpos": float("nan")}}, "sensor_sd.jointpos must be a finite number"),
        ({"actuator_sd": True}, "[target.noise] actuator_sd must be a finite number in [0, 1]"),
        ({"parameters": [{"kind": "geom_friction", "geom": "*"}]}, "1 is missing sd"),
        (
            {"parameters": [{"kind": "joint_damping", "joint": "x", "sd": -1}]},
            "1 sd must be a finite",
        ),
        ({"parameters": [{"kind": "mass", "body": "x", "sd": 1}]}, "1 kind must be one of"),
    ],
)
def test_bad_noise_settings_are_refused_in_one_line(noise, message):
    with pytest.raises(ConfigError) as err:
        parse_target({"target": {**TABLE1, "noise": noise}}, "t.toml")
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_bad_noise_file_is_refused_by_eea_run_before_anything_is_written(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text(
        parse_target({"target": TABLE1}, "t").to_toml()
        + "[target.noise]\n[[target.noise.parameters]]\n"
        + 'kind = "joint_damping"\njoint = "nope"\nsd = 0.1\n'
    )
    done = eea("run", "--out", str(tmp_path / "run"), "--target", str(path), "--passes", "1")
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "nope" in done.stderr
    assert not (tmp_path / "run").exists()


TINY = (
    "[run]\npasses = 3\nseed = 5\nthreads = 1\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 60\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


@pytest.fixture
def noisy_run(tmp_path):
    """A configuration, a noisy target file and an uninterrupted run's passes.csv."""
    target = tmp_path / "noisy.toml"
    target.write_text(parse_target({"target": {**TABLE1, "noise": NOISY}}, "t").to_toml())
    (tmp_path / "c.toml").write_text(TINY)
    done = eea(
        "run",
        "--out",
        str(tmp_path / "ref"),
        "--config",
        str(tmp_path / "c.toml"),
        "--target",
        str(target),
        "--quiet",
    )
    assert done.returncode == 0, done.stderr
    return tmp_path / "c.toml", target, (tmp_path / "ref" / "passes.csv").read_bytes()


@pytest.mark.slow
def test_a_killed_noisy_run_resumes_to_the_same_passes(tmp_path, noisy_run):
    from tests.helpers import killed_run

    config, target, reference = noisy_run
    out = tmp_path / "run"
    killed_run("written:1", "--out", str(out), "--config", str(config), "--target", str(target))
    assert eea("resume", str(out), "--quiet").returncode == 0
    assert (out / "passes.csv").read_bytes() == reference


@pytest.mark.slow
def test_a_noisy_target_through_eea_target_gives_the_same_run(tmp_path, noisy_run):
    import shlex
    import sys

    config, target, reference = noisy_run
    out = tmp_path / "cmd"
    cmd = shlex.join([sys.executable, "-m", "eea", "target", "--target", str(target)])
    done = eea("run", "--out", str(out), "--config", str(config), "--target-cmd", cmd, "--quiet")
    assert done.returncode == 0, done.stderr
    assert (out / "passes.csv").read_bytes() == reference
