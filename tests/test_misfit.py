"""The misfit check (``[estimation] misfit_check``): a failed search told from a wrong model."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cli import main
from eea.config import from_dict
from eea.cycle.algorithm import run_cycle
from eea.cycle.estimation import STATUS_TOLERANCE
from eea.cycle.misfit import RESTARTS, check_misfit, merged, verdict
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.outputs.misfits import misfit_section
from eea.outputs.summary import run_summary
from eea.rollout import make_engine
from eea.runs.store import MISFIT_COLUMNS, read_passes
from eea.runs.targets import SimulatedTarget, parse_target
from eea.search.base import SearchResult
from tests.helpers import (
    parameters_toml,
    refused_config,
    resumes_bit_for_bit,
    target_run,
    tiny_run,
)

TWO_MASSES = [
    {"kind": "body_mass", "body": "torso", "range": [0.0, 3.0]},
    {"kind": "body_mass", "body": "lower_back", "range": [0.0, 3.0]},
]
TRUTH = [
    {"kind": "body_mass", "body": "torso", "value": 1.2},
    {"kind": "body_mass", "body": "lower_back", "value": 0.0},  # on its bound
]
WEAKER = [  # nothing the two masses can say: weaker knee servos, armature everywhere
    {"kind": "servo_kp", "actuator": "knee_*", "value": 50.0},
    {"kind": "joint_armature", "joint": "*", "value": 0.02},
]


def _problem(passes: int = 1) -> Problem:
    return Problem.build(
        from_dict(
            {
                "run": {"passes": passes, "seed": 3, "threads": 1},
                "exploration": {"population": 8, "generations": 2, "steps": 100},
                "estimation": {
                    "header": 40,
                    "misfit_check": "restarts",
                    "parameters": TWO_MASSES,
                },
            }
        )
    )


def _target(problem: Problem, model: list | None = None) -> SimulatedTarget:
    table = {"parameters": TRUTH, **({"model": model} if model else {})}
    return SimulatedTarget(
        problem.robot, parse_target({"target": table}, "t"), make_engine("auto", 1)
    )


def test_the_verdict_reads_how_independent_searches_agree():
    # one search reaches the bound: the others had failed
    assert verdict(np.array([0.93, 0.9999995, 0.95]), 1.0, STATUS_TOLERANCE) == "fits"
    # the two best agree on a shortfall of 0.09: a wrong model
    assert verdict(np.array([0.905, 0.91, 0.88]), 1.0, STATUS_TOLERANCE) == "misfit"
    # they disagree by more than a quarter of it: the search's
    assert verdict(np.array([0.92, 0.97, 0.90]), 1.0, STATUS_TOLERANCE) == "unconverged"
    # a noisy target's own repeat fitness is the bound
    assert verdict(np.array([0.9, 0.8995, 0.7]), 0.9002, STATUS_TOLERANCE) == "fits"


def test_merged_keeps_the_best_search_first_and_the_population_size():
    def result(fitness, rows, evaluations):
        f = np.array([fitness, fitness - 0.1, fitness - 0.2])
        g = np.full((3, 2), float(rows))
        return SearchResult(g[0], fitness, evaluations, 2 * evaluations, 1, g, f)

    both = merged([result(0.9, 0, 10), result(0.95, 1, 20), result(0.95, 2, 30)])
    assert both.fitness == 0.95 and (both.genome == 1).all()  # the first of equals
    assert both.population.shape == (3, 2) and (both.population[0] == 1).all()
    np.testing.assert_array_equal(both.population_fitness, [0.95, 0.95, 0.9])
    assert (both.evaluations, both.rollouts, both.unstable) == (60, 120, 3)


def test_a_wrong_model_is_called_a_misfit_by_searches_that_agree():
    problem = _problem()
    ((record, _),) = run_cycle(problem, make_engine("auto", 1), _target(problem, WEAKER))
    assert record.estimate_status == "misfit"
    fits = np.array(record.misfit_searches)
    assert len(fits) == 1 + RESTARTS and fits.max() < 1 - 0.05  # far short of a fit
    assert record.estimation.fitness == fits.max()  # the estimate is the best search's


def test_a_failed_search_of_a_model_that_fits_is_found_and_replaced_by_the_truth():
    problem, engine = _problem(), make_engine("auto", 1)
    target = _target(problem)
    controller = np.random.default_rng(1).uniform(-1, 1, problem.robot.shape.weights)
    trials = [target.trial(controller, 100)]
    fitness = estimation_fitness(problem, engine, trials)
    wrong = np.array([[0.9, 0.9]])  # both masses far off: what a trapped search returns
    f = float(fitness(wrong)[0][0])
    failed = SearchResult(wrong[0], f, 1, 1, 0, wrong, np.array([f]))
    checked = check_misfit(problem, engine, trials, failed, "ok", -np.inf, float("nan"), 1)
    assert f < 0.99 and checked.searches[0] == f  # suspected: short of the bound
    assert checked.status in ("ok", "ambiguous") and checked.estimation.fitness > 1 - 1e-4
    found = problem.space.decode(checked.estimation.genome)[0]
    np.testing.assert_allclose(found, [1.2, 0.0], atol=0.02)  # the truth, its bound included


def test_an_estimate_that_fits_is_not_checked():
    problem, engine = _problem(), make_engine("auto", 1)
    ((record, _),) = run_cycle(problem, engine, _target(problem))
    assert record.estimation.fitness > 1 - STATUS_TOLERANCE
    assert record.estimate_status == "ok" and record.misfit_searches == ()


CONFIG = (
    "[run]\npasses = 3\nseed = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 60\nensemble = 1\n[estimation]\npopulation = 8\ngenerations = 2\n"
    'misfit_check = "restarts"\n'
)


def test_the_check_is_recorded_and_resumes_bit_for_bit(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    rows = read_passes(out)
    assert MISFIT_COLUMNS[0] in rows[0]
    checked = [r for r in rows if r["misfit_searches"]]
    assert checked  # the tiny budget leaves every estimate short of the truth
    for r in checked:
        fits = [float(v) for v in r["misfit_searches"].split()]
        assert len(fits) == 1 + RESTARTS and max(fits) == pytest.approx(r["estimation_fitness"])
        assert r["estimate_status"] in ("misfit", "unconverged", "ok", "ambiguous")
    resumes_bit_for_bit(tmp_path, CONFIG, out, cuts=("written:1", "estimation:2:1"))


def test_a_bad_misfit_check_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, '[estimation]\nmisfit_check = "twice"\n')
    assert "misfit_check" in err and "restarts" in err and "off" in err


STOPPING = (
    "[run]\npasses = 4\nseed = 3\nthreads = 1\nmisfit_stop = 1\n"
    "[exploration]\npopulation = 8\ngenerations = 2\nsteps = 100\n"
    '[estimation]\nheader = 40\nmisfit_check = "restarts"\n' + parameters_toml(TWO_MASSES)
)


def test_a_run_stops_where_no_declared_simulator_explains_the_target(tmp_path, capsys):
    out, _ = target_run(tmp_path, STOPPING, {"parameters": TRUTH, "model": WEAKER})
    rows = read_passes(out)
    assert len(rows) == 1 and rows[0]["estimate_status"] == "misfit"  # stopped after pass 1
    (said,) = [line for line in run_summary(out) if "no declared simulator" in line]
    assert said.startswith("stopped after pass 1:") and "[[estimation.parameters]]" in said
    assert "Does the declared model explain the target?" in "\n".join(misfit_section([out]))
    capsys.readouterr()
    assert main(["resume", str(out), "--passes", "6"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "misfit_stop" in err and "cannot be extended" in err


def test_the_stop_without_the_check_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, "[run]\nmisfit_stop = 2\n")
    assert "misfit_stop needs [estimation] misfit_check" in err
