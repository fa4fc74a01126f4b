"""[[estimation.trial_parameters]]: unknowns with their own value in every trial."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from eea.config import from_dict
from eea.config.files import config_toml
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness, fit_trial_values, guided_fitness, trial_profile
from eea.cycle.trial import Recording
from eea.cycle.trial_values import with_trial_values
from eea.errors import ConfigError
from eea.runs.targets import load_target
from tests.conftest import make_tiny_config

STEPS = 80
FRICTION = {"kind": "geom_friction", "geom": "*", "range": [0.8, 1.2]}
FRICTIONS = (0.9, 1.2, 0.8)  # each trial's floor: grid values of 5 levels over the range


def _problem(trial_parameters: list | None = None, **estimation) -> Problem:
    est = {"header": 60, "trial_levels": 5, **estimation}
    if trial_parameters:
        est["trial_parameters"] = trial_parameters
    return Problem.build(make_tiny_config(estimation=est))


def _trials(problem: Problem, engine, rng) -> tuple[list[Recording], np.ndarray]:
    """Trials of the paper's target, each on its own floor (FRICTIONS); and the truth's genome."""
    space, robot = problem.space, problem.robot
    truth = space.encode(load_target("paper").truth(robot, space))
    sims = space.simulators(np.repeat(truth, len(FRICTIONS), axis=0))
    sims = with_trial_values(sims, problem.trials, np.array(FRICTIONS)[:, None])
    controllers = rng.uniform(-1, 1, (len(FRICTIONS), robot.shape.weights))
    out = engine.rollout(robot, sims, controllers, STEPS)
    recordings = [
        Recording(controllers[i], out.sensors[i], out.com[i], robot.forward)
        for i in range(len(FRICTIONS))
    ]
    return recordings, truth


def test_each_trials_own_friction_is_found_and_the_truth_then_fits_exactly(engine, rng):
    problem = _problem([FRICTION])
    recordings, truth = _trials(problem, engine, rng)
    values, per_trial, unstable, _ = fit_trial_values(problem, engine, recordings, truth)
    np.testing.assert_array_equal(values[0, :, 0], FRICTIONS)
    np.testing.assert_allclose(per_trial, 1.0, atol=1e-12)
    assert not unstable.any()
    fitness, _ = estimation_fitness(problem, engine, recordings)(truth)  # the profile
    assert fitness[0] == pytest.approx(1.0, abs=1e-12)
    shared = estimation_fitness(_problem(), engine, recordings)(truth)[0][0]
    assert shared < 1.0 - 1e-4  # one floor for every trial cannot fit them: the bias
    held = estimation_fitness(problem, engine, recordings, values[0])(truth)[0][0]
    assert held == pytest.approx(1.0, abs=1e-12)  # held at the fitted values: the same fit


def test_the_trial_profile_peaks_exactly_at_each_trials_own_value(engine, rng):
    problem = _problem([FRICTION])
    recordings, truth = _trials(problem, engine, rng)
    fits = trial_profile(problem, engine, recordings, truth)  # (levels, trials)
    grid = problem.trials.grid[0]
    assert fits.shape == (len(grid), len(FRICTIONS))
    own = np.searchsorted(grid, FRICTIONS)
    np.testing.assert_allclose(fits[own, np.arange(len(FRICTIONS))], 1.0, atol=1e-12)
    others = np.ones_like(fits, bool)
    others[own, np.arange(len(FRICTIONS))] = False
    assert (fits[others] < 1.0 - 1e-6).all()  # another floor does not reproduce the trial
    _, per_trial, _, _ = fit_trial_values(problem, engine, recordings, truth)
    np.testing.assert_array_equal(fits.max(axis=0), per_trial[0])  # what the fit maximises
    with pytest.raises(ValueError, match=r"trial parameter 1 is not in \[0, 1\)"):
        trial_profile(problem, engine, recordings, truth, parameter=1)


def test_trial_parameters_survive_the_run_config_file():
    config = make_tiny_config(estimation={"trial_parameters": [FRICTION], "trial_levels": 7})
    again = from_dict(tomllib.loads(config_toml(config)))
    assert again.estimation.trial_parameters == config.estimation.trial_parameters
    assert again.estimation.trial_levels == 7
    assert from_dict(tomllib.loads(config_toml(make_tiny_config()))) == make_tiny_config()


@pytest.mark.parametrize(
    "table, message",
    [
        (
            {"kind": "sensor_lag", "sensor": "T1", "range": [0, 3]},
            r"\[\[estimation.trial_parameters\]\] 1 kind must be a continuous kind",
        ),
        (
            {"kind": "geom_friction", "geom": "no_such_geom", "range": [0.5, 1.0]},
            r"\[\[estimation.trial_parameters\]\] 1: geom 'no_such_geom' is not in",
        ),
        (
            {"kind": "body_mass", "body": "torso", "range": [0.0, 1.0]},
            r"body_mass of 'torso' is also an \[\[estimation.parameters\]\] unknown",
        ),
        (
            {"kind": "geom_friction", "geom": "*", "range": [1.2, 0.8]},
            r"\[\[estimation.trial_parameters\]\] 1 range must have low <= high",
        ),
    ],
)
def test_bad_trial_parameters_are_refused_in_one_line(table, message):
    with pytest.raises(ConfigError, match=message):
        _problem([table])


def test_trial_levels_out_of_range_is_refused():
    with pytest.raises(ConfigError, match=r"\[estimation\] trial_levels must be in \[2, 1001\]"):
        make_tiny_config(estimation={"trial_levels": 1})


class _Counting:
    """An engine that counts the rollouts it is asked to run."""

    def __init__(self, engine):
        self.inner, self.rollouts = engine, 0
        self.name, self.threads = engine.name, engine.threads

    def rollout(self, robot, params, controllers, steps, *args, **kwargs):
        self.rollouts += len(params)
        return self.inner.rollout(robot, params, controllers, steps, *args, **kwargs)


def test_the_profiled_search_scores_every_candidate_at_its_own_trial_values(engine, rng):
    problem = _problem([FRICTION])  # trial_fit = "profile", the default
    recordings, truth = _trials(problem, engine, rng)
    counted = _Counting(engine)
    found = estimate(problem, counted, recordings, np.random.default_rng(3), truth[0])
    assert found.fitness == pytest.approx(1.0, abs=1e-9)  # the truth, at its own floors
    np.testing.assert_array_equal(found.trial_values[:, 0], FRICTIONS)
    levels = problem.config.estimation.trial_levels
    # every candidate at every level of every trial, then the best's own fit once more
    assert found.rollouts == (found.evaluations + 1) * len(FRICTIONS) * levels
    assert found.rollouts == counted.rollouts  # what the engine was asked to run
    guided = guided_fitness(problem, engine, recordings)(truth)
    assert guided[0][0] == pytest.approx(1.0, abs=1e-12) and guided[2][0] == pytest.approx(1.0)


TINY_RUN = """
[run]
passes = 2
seed = 5
threads = 1
[exploration]
population = 8
generations = 2
steps = 60
[estimation]
population = 8
generations = 2
trial_levels = 3
[[estimation.trial_parameters]]
kind = "geom_friction"
geom = "*"
range = [0.9, 1.1]
"""


def test_a_run_records_each_trials_values_and_resumes_to_the_same_bits(tmp_path):
    from eea.cli import main
    from eea.runs.store import load_pass
    from tests.helpers import killed_run, tiny_run
    from tests.test_resume import assert_same, snapshot

    straight = tiny_run(tmp_path, TINY_RUN, "straight")
    assert load_pass(straight, 2)["trial_values"].shape == (2, 1)
    assert set(np.unique(load_pass(straight, 2)["trial_values"])) <= {0.9, 1.0, 1.1}
    (tmp_path / "cut.toml").write_text(TINY_RUN)
    cut = tmp_path / "cut"
    killed_run("estimation:2:1", "--out", str(cut), "--config", str(tmp_path / "cut.toml"))
    assert main(["resume", str(cut), "--quiet"]) == 0  # killed inside pass 2's estimation
    assert_same(snapshot(straight), snapshot(cut))
