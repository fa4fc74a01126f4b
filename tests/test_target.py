"""Target files, the built-in Table 1 target, and the simulated target's trials."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.estimation import estimate
from eea.cycle.metrics import rolling_mean_fitness
from eea.cycle.problem import Problem
from eea.errors import ConfigError
from eea.robot.controller import PAPER
from eea.robot.simparams import SimParams, paper_space
from eea.runs.targets import SimulatedTarget, load_target, parse_target


def test_paper_target_is_table_1():
    spec = load_target("paper")
    np.testing.assert_array_equal(spec.masses, [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4])
    np.testing.assert_array_equal(spec.lags, [15, 7, 19, 4, 10, 5, 18, 16])


def test_target_file_round_trip(tmp_path):
    spec = load_target("paper")
    path = tmp_path / "t.toml"
    path.write_text(spec.to_toml())
    again = load_target(str(path))
    np.testing.assert_array_equal(again.masses, spec.masses)
    np.testing.assert_array_equal(again.lags, spec.lags)


GOOD = {"masses": [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4], "lags": [1] * 8}


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({**GOOD, "mass": 1}, "unknown key 'mass'"),
        ({"lags": GOOD["lags"]}, "missing [target] masses"),
        ({**GOOD, "masses": [1.0] * 8}, "masses must be a list of 9"),
        ({**GOOD, "masses": [1.0] * 8 + [-1.0]}, "masses[8] must be a finite number in (0"),
        ({**GOOD, "masses": [1.0] * 8 + [float("inf")]}, "masses[8] must be a finite"),
        ({**GOOD, "lags": [1] * 7}, "lags must be a list of 8"),
        ({**GOOD, "lags": [1] * 7 + [21]}, "lags[7] must be a whole number in [0, 20]"),
        ({**GOOD, "lags": [1] * 7 + [2.0]}, "lags[7] must be a whole number"),
        ({**GOOD, "lags": [-1] + [1] * 7}, "lags[0] must be a whole number in [0, 20]"),
    ],
)
def test_bad_target_files_are_refused(table, message, robot):
    with pytest.raises(ConfigError) as err:
        parse_target({"target": table}, "t.toml").simulator(robot)
    assert message in str(err.value)


def test_unknown_target_name():
    with pytest.raises(ConfigError, match="neither a built-in target"):
        load_target("papr")


def test_trials_are_counted_and_recorded(robot, engine, rng):
    target = SimulatedTarget(robot, load_target("paper"), engine)
    rec = target.trial(rng.uniform(-1, 1, PAPER.weights), 50)
    rec2 = target.trial(rng.uniform(-1, 1, PAPER.weights), 50)
    assert target.trials == 2
    assert rec.sensors.shape == (50, 8) and rec.com.shape == (51, 3)
    np.testing.assert_array_equal(rec.sensors[:15, 0], 0.0)  # T1's lag of 15 steps
    assert rec.sensors[15, 0] == 1.0  # then the standing foot's touch arrives
    assert not np.array_equal(rec.sensors, rec2.sensors)


def test_true_simulator_reproduces_the_target_exactly(robot, engine, rng, tiny_config):
    spec = load_target("paper")
    target = SimulatedTarget(robot, spec, engine)
    controllers = rng.uniform(-1, 1, (3, PAPER.weights))
    recordings = [target.trial(c, 100) for c in controllers]
    truth = SimParams(spec.masses[None], spec.lags[None]).repeat(3)
    candidate = engine.rollout(robot, truth, controllers, 20)  # header only
    actual = np.stack([r.sensors for r in recordings])
    assert rolling_mean_fitness(actual, candidate.sensors[None]) == 1.0
    # and the estimation phase scores an exact encoding of the truth as 1.0
    space = paper_space(robot)
    genome = space.encode(space.join(spec.masses - robot.default_masses, spec.lags))
    config = tiny_config(estimation={"population": 8, "generations": 1})
    result = estimate(Problem.build(config, robot), engine, recordings, rng, seed_genome=genome)
    assert result.fitness == 1.0
    np.testing.assert_array_equal(result.genome, genome[0])
