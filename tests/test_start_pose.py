"""Recorded start poses: a trial's measured start, and candidates that start from it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness, start_poses
from eea.rollout import NumpyEngine, load_error
from eea.runs.ledger import Ledger, LedgeredTarget
from eea.runs.target_program import TrialError, parse_recording, recording_json
from eea.runs.targets import SimulatedTarget, load_target, parse_target
from tests.conftest import ENGINE_NAMES, make, make_tiny_config

STEPS = 80
needs_c = pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")


def _jittered(robot, rng, n: int, sd: float = 0.004) -> np.ndarray:
    """n start poses: the start keyframe with every dof moved by N(0, sd)."""
    import mujoco

    key = robot.model.key_qpos[robot.stand_key]
    out = np.empty((n, robot.model.nq))
    for i in range(n):
        q = key.copy()
        mujoco.mj_integratePos(robot.model, q, rng.normal(0, sd, robot.model.nv), 1.0)
        out[i] = q
    return out


def test_the_keyframe_as_start_is_the_rollout_without_one(robot, engine, rng):
    sims = load_target("paper").simulator(robot).tile(3)
    controllers = rng.uniform(-1, 1, (3, robot.shape.weights))
    plain = engine.rollout(robot, sims, controllers, STEPS)
    key = np.tile(robot.model.key_qpos[robot.stand_key], (3, 1))
    keyed = engine.rollout(robot, sims, controllers, STEPS, start=key)
    np.testing.assert_array_equal(keyed.sensors, plain.sensors)
    np.testing.assert_array_equal(keyed.com, plain.com)


@needs_c
def test_each_rollout_starts_from_its_own_pose_in_every_engine(robot, rng):
    """One batch of shared simulators with four starts: each row is its own single rollout,
    both engines agree, and a moved start moves the first centre of mass."""
    sim = load_target("paper").simulator(robot)
    controllers = np.tile(rng.uniform(-1, 1, robot.shape.weights), (4, 1))
    starts = _jittered(robot, rng, 4)
    c = make("c", 2).rollout(robot, sim.tile(4), controllers, STEPS, start=starts)
    n = NumpyEngine(2).rollout(robot, sim.tile(4), controllers, STEPS, start=starts)
    np.testing.assert_allclose(c.sensors, n.sensors, atol=1e-9)
    np.testing.assert_allclose(c.com, n.com, atol=1e-9)
    for i in (0, 3):
        one = make("c", 1).rollout(robot, sim, controllers[:1], STEPS, start=starts[i : i + 1])
        np.testing.assert_array_equal(one.sensors[0], c.sensors[i])
        np.testing.assert_array_equal(one.com[0], c.com[i])
    plain = make("c", 1).rollout(robot, sim, controllers[:1], STEPS)
    assert not np.array_equal(plain.com[0, 0], c.com[0, 0])
    assert np.abs(c.com[:, 0] - plain.com[0, 0]).max() < 0.05  # millimetres, not metres


@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_a_start_of_the_wrong_shape_or_not_finite_is_refused(robot, name):
    sim = load_target("paper").simulator(robot)
    controller = np.zeros((1, robot.shape.weights))
    with pytest.raises(ValueError, match=rf"need \(1, {robot.model.nq}\) start poses"):
        make(name, 1).rollout(robot, sim, controller, 5, start=np.zeros((1, 3)))
    bad = robot.model.key_qpos[robot.stand_key][None].copy()
    bad[0, 2] = np.nan
    with pytest.raises(ValueError, match="not finite|NaN"):
        make(name, 1).rollout(robot, sim, controller, 5, start=bad)


def _noisy(problem, **noise) -> SimulatedTarget:
    table = {"masses": list(load_target("paper").masses), "lags": [3] * 8, "noise": noise}
    return SimulatedTarget(problem.robot, parse_target({"target": table}, "t"), NumpyEngine(1))


def test_a_start_jittered_trial_is_fitted_exactly_by_the_truth_from_its_recorded_start(rng):
    """The point of recording the start: with start jitter alone the truth scores exactly 1
    from the recorded poses, and below 1 from the keyframe (the paper's assumption)."""
    scores = {}
    for start in ("recorded", "keyframe"):
        problem = Problem.build(make_tiny_config(estimation={"header": 60, "start": start}))
        target = _noisy(problem, seed=1, start_qpos_sd=0.002)
        recordings = [
            target.trial(rng.uniform(-1, 1, problem.robot.shape.weights), STEPS) for _ in range(2)
        ]
        assert all(r.start is not None for r in recordings)
        assert not np.array_equal(recordings[0].start, recordings[1].start)
        spec = target.spec
        truth = problem.space.encode(spec.truth(problem.robot, problem.space))
        for name in ENGINE_NAMES:  # a noisy target's trials run on the NumPy engine
            f, _ = estimation_fitness(problem, make(name, 1), recordings)(np.atleast_2d(truth))
            scores[start, name] = float(f[0])
    assert scores["recorded", "numpy"] == 1.0
    assert scores.get(("recorded", "c"), 1.0) == pytest.approx(1.0, abs=1e-12)  # rounding
    assert scores["keyframe", "numpy"] < 0.999


def test_a_trial_without_a_start_starts_from_the_keyframe(rng):
    problem = Problem.build(make_tiny_config())
    noise_free = _noisy(problem)  # no term active: the noise-free target
    clean = noise_free.trial(rng.uniform(-1, 1, problem.robot.shape.weights), STEPS)
    assert clean.start is None and start_poses(problem, [clean]) is None
    jittered = _noisy(problem, seed=2, start_qpos_sd=0.002)
    moved = jittered.trial(rng.uniform(-1, 1, problem.robot.shape.weights), STEPS)
    poses = start_poses(problem, [clean, moved])
    key = problem.robot.model.key_qpos[problem.robot.stand_key]
    np.testing.assert_array_equal(poses, np.stack([key, moved.start]))


def test_the_start_pose_survives_the_ledger_and_the_target_protocol(robot, rng, tmp_path):
    problem = Problem.build(make_tiny_config())
    target = _noisy(problem, seed=3, start_qpos_sd=0.002)
    ledger = Ledger(tmp_path)
    controller = rng.uniform(-1, 1, robot.shape.weights)
    made = LedgeredTarget(target, ledger).trial(controller, STEPS)
    again, _ = ledger.read(1)
    np.testing.assert_array_equal(again.start, made.start)
    doc = json.loads(json.dumps(recording_json(made)))
    parsed = parse_recording(doc, controller, STEPS, robot.wiring, robot.model.nq)
    np.testing.assert_array_equal(parsed.start, made.start)
    with pytest.raises(TrialError, match=rf"recording start must have shape \[{robot.model.nq}\]"):
        parse_recording({**doc, "start": [0.0] * 3}, controller, STEPS, robot.wiring, 15)
    with pytest.raises(TrialError, match="recording start holds a NaN"):
        bad = {**doc, "start": [float("nan")] * robot.model.nq}
        parse_recording(bad, controller, STEPS, robot.wiring, robot.model.nq)


def test_the_paper_preset_starts_every_candidate_from_the_keyframe():
    from eea.config.presets import preset_config

    assert preset_config("paper").estimation.start == "keyframe"
    assert preset_config(None).estimation.start == "recorded"
