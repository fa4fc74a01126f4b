"""The resolved problem: a run's configuration, robot, unknowns and ensemble, built once."""

from __future__ import annotations

import numpy as np

import eea.cycle.problem
from eea.cycle.problem import Problem
from eea.robot.simparams import estimation_space
from tests.helpers import tiny_run

CONFIG = (
    "[run]\npasses = 2\nseed = 3\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 40\nensemble = 2\nensemble_mass_sd = 0.1\n[estimation]\npopulation = 8\n"
    "generations = 2\n"
)


def test_a_run_resolves_its_estimation_space_once(tmp_path, monkeypatch):
    calls = []

    def counted(config, robot):
        calls.append(robot)
        return estimation_space(config, robot)

    monkeypatch.setattr(eea.cycle.problem, "estimation_space", counted)
    tiny_run(tmp_path, CONFIG)
    assert len(calls) == 1


def test_the_problem_holds_the_papers_space_and_ensemble(robot, tiny_config):
    config = tiny_config(exploration={"ensemble": 3, "ensemble_mass_sd": 0.2})
    problem = Problem.build(config, robot)
    assert problem.robot is robot
    assert problem.space.n_genes == 17
    assert problem.space.names[0] == "mass_increase_1" and problem.space.names[-1] == "lag_8"
    assert problem.ensemble.size == 3 and problem.ensemble.mass_sd == 0.2
    np.testing.assert_array_equal(problem.ensemble.mass_columns, np.arange(9))
    np.testing.assert_array_equal(problem.ensemble.max_lag, np.full(8, 20))
    # masses drawn within default + [0, 3] kg, as the estimation's prior
    np.testing.assert_array_equal(problem.ensemble.low_masses, robot.default_masses)
    np.testing.assert_array_equal(problem.ensemble.high_masses, robot.default_masses + 3.0)
