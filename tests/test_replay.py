"""[estimation] drive = "replay": candidates' networks read the target's recorded inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.errors import ConfigError
from eea.rollout import CEngine, NumpyEngine, load_error
from eea.runs.targets import SimulatedTarget, load_target, parse_target
from tests.conftest import ENGINE_NAMES, make, make_tiny_config

STEPS = 120


def test_replaying_what_the_network_read_retraces_the_closed_loop(robot, engine, rng):
    sims = load_target("paper").simulator(robot).tile(3)
    controllers = rng.uniform(-1, 1, (3, robot.shape.weights))
    closed = engine.rollout(robot, sims, controllers, STEPS)
    replayed = engine.rollout(robot, sims, controllers, STEPS, inputs=closed.sensors)
    np.testing.assert_array_equal(replayed.sensors, closed.sensors)
    np.testing.assert_array_equal(replayed.com, closed.com)
    other = engine.rollout(robot, sims, controllers, STEPS, inputs=closed.sensors[::-1])
    assert not np.array_equal(other.com, closed.com)  # another input drives another walk


@pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")
def test_the_compiled_replay_is_the_reference_replay(robot, rng):
    sims = load_target("paper").simulator(robot).tile(4)
    controllers = rng.uniform(-1, 1, (4, robot.shape.weights))
    given = rng.uniform(-1, 1, (4, STEPS + 5, robot.shape.inputs))  # longer than needed
    ref = NumpyEngine(1).rollout(robot, sims, controllers, STEPS, inputs=given)
    fast = CEngine(2).rollout(robot, sims, controllers, STEPS, inputs=given)
    np.testing.assert_allclose(fast.sensors, ref.sensors, atol=1e-9)
    np.testing.assert_allclose(fast.com, ref.com, atol=1e-9)
    np.testing.assert_allclose(fast.motors, ref.motors, atol=1e-9)
    closed = CEngine(1).rollout(robot, sims, controllers, STEPS)
    assert not np.allclose(fast.com, closed.com)  # the inputs drove the networks


@pytest.mark.parametrize("name", ENGINE_NAMES)
@pytest.mark.parametrize(
    "shape, message",
    [((2, STEPS - 1), "need \\(2, >= 120, 8\\) replayed inputs"), ((3, STEPS), "need")],
)
def test_replayed_inputs_too_short_or_for_another_batch_are_refused(robot, name, shape, message):
    sims = load_target("paper").simulator(robot).tile(2)
    controllers = np.zeros((2, robot.shape.weights))
    bad = np.zeros((*shape, robot.shape.inputs))
    with pytest.raises(ValueError, match=message):
        make(name).rollout(robot, sims, controllers, STEPS, inputs=bad)
    nan = np.zeros((2, STEPS, robot.shape.inputs))
    nan[1, 3, 2] = np.nan
    with pytest.raises(ValueError, match="replayed input holds a NaN"):
        make(name).rollout(robot, sims, controllers, STEPS, inputs=nan)


def _fitness(drive: str, noise: dict | None, rng) -> tuple[float, float]:
    # random controllers: the health rule off, so that no trial ends in a fall
    off = {"fall_height": 0.0, "max_tilt": 180.0}
    problem = Problem.build(make_tiny_config(estimation={"drive": drive, "header": 60}, robot=off))
    table = {**{"masses": list(load_target("paper").masses), "lags": [3] * 8}}
    spec = parse_target({"target": {**table, **({"noise": noise} if noise else {})}}, "t")
    target = SimulatedTarget(problem.robot, spec, NumpyEngine(1))
    recordings = [target.trial(rng.uniform(-1, 1, problem.robot.shape.weights), STEPS)]
    truth = problem.space.encode(spec.truth(problem.robot, problem.space))
    wrong = problem.space.encode(
        spec.truth(problem.robot, problem.space) + 0.5 * problem.space.is_mass
    )
    f, _ = estimation_fitness(problem, NumpyEngine(1), recordings)(np.vstack([truth, wrong]))
    return float(f[0]), float(f[1])


def test_replay_scores_the_truth_1_and_under_sensor_noise_only_the_noise_is_left(rng):
    truth, wrong = _fitness("replay", None, rng)
    assert truth == 1.0 and wrong < 1.0
    noisy_truth, _ = _fitness("replay", {"seed": 2, "sensor_sd": 0.02}, rng)
    # the angles (half the inputs) carry N(0, 0.02): E|e| = 0.02 sqrt(2 / pi) of misfit each
    expected = 1 - 0.5 * 0.02 * math.sqrt(2 / math.pi)
    assert noisy_truth == pytest.approx(expected, abs=0.0015)
    closed_truth, _ = _fitness("closed_loop", {"seed": 2, "sensor_sd": 0.02}, rng)
    assert closed_truth <= noisy_truth  # closed loop: the noise also moves the walk


def test_an_unknown_drive_is_refused():
    with pytest.raises(ConfigError, match="drive must be one of closed_loop, replay"):
        make_tiny_config(estimation={"drive": "open"})
