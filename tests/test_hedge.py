"""The hedge (``[exploration] hedge``): where the estimate misfits, the trials choose."""

from __future__ import annotations

import math

import numpy as np

from eea.config import from_dict
from eea.cycle.exploration import forward_distance
from eea.cycle.hedge import SOURCES, choose_source, explore_source, prior_simulators
from eea.cycle.problem import Problem
from eea.outputs.misfits import misfit_section
from eea.robot.simparams import SimParams
from eea.rollout import make_engine
from eea.runs.store import HEDGE_COLUMNS, read_passes
from eea.search.base import HEDGE, pass_rng
from tests.helpers import parameters_toml, refused_config, resumes_bit_for_bit, target_run
from tests.test_misfit import TRUTH, TWO_MASSES, WEAKER


def test_a_confirmed_misfit_tries_each_source_once_then_the_farthest_on_average():
    assert choose_source((("estimate", 1.0),), misfit=False) == "estimate"
    history = (("estimate", 1.0),)
    assert choose_source(history, misfit=True) == "randomised"  # untried first
    history += (("randomised", 3.0),)
    assert choose_source(history, misfit=True) == "model"
    history += (("model", 2.0),)
    assert choose_source(history, misfit=True) == "randomised"  # 3.0 against 2.0 and 1.0
    history += (("randomised", math.nan),)  # it fell: 0 m, so its mean is 1.5
    assert choose_source(history, misfit=True) == "model"
    history += (("model", 1.0), ("estimate", 3.0))  # means 2.0, 1.5, 1.5
    assert choose_source(history, misfit=True) == "estimate"
    assert choose_source((("estimate", 2.0), ("randomised", 2.0), ("model", 2.0)), True) == (
        "estimate"  # ties: the estimate's own exploration
    )


def test_the_hedge_never_ranks_a_source_below_one_whose_every_trial_walked_less():
    rng = np.random.default_rng(7)
    for _ in range(500):
        n = int(rng.integers(3, 12))
        sources = [SOURCES[i] for i in rng.permutation(3)] + list(rng.choice(SOURCES, n - 3))
        walks = rng.normal(2.0, 2.0, n)
        walks[rng.random(n) < 0.1] = np.nan  # falls
        history = tuple(zip(sources, walks.tolist()))
        chosen = choose_source(history, misfit=True)
        mine = np.nan_to_num([w for s, w in history if s == chosen], nan=0.0)
        for other in SOURCES:
            theirs = np.nan_to_num([w for s, w in history if s == other], nan=0.0)
            assert not theirs.min() > mine.max()  # never below a source that walked farther


def _problem() -> Problem:
    config = {
        "run": {"passes": 1, "seed": 5, "threads": 1},
        "exploration": {"population": 8, "generations": 2, "steps": 80, "hedge": "sources"},
        "estimation": {"misfit_check": "restarts", "parameters": TWO_MASSES},
        "baselines": {"noise_simulators": 3},
    }
    return Problem.build(from_dict(config))


def test_the_randomised_source_explores_over_its_prior_draw_and_predicts_by_it():
    problem, engine = _problem(), make_engine("auto", 1)
    explored = explore_source(problem, engine, 2, "randomised")
    again = explore_source(problem, engine, 2, "randomised")
    np.testing.assert_array_equal(explored.controller, again.controller)  # one seed, one answer
    prior = prior_simulators(problem.space, pass_rng(5, 2, HEDGE), 3)
    assert prior.values.std(axis=0).max() > 0  # three different simulators of the prior
    tiled = np.repeat(explored.controller[None], 3, axis=0)
    walked = forward_distance(engine.rollout(problem.robot, prior, tiled, 80).com, (0, 1.0))
    assert explored.predicted == float(walked.mean()) and explored.predicted_sd > 0
    assert explored.search.fitness == float(walked.mean())  # its fitness is that mean
    default = SimParams.default(problem.robot, fields=problem.space.fields)
    np.testing.assert_array_equal(explored.simulator.values, default.values)
    model = explore_source(problem, engine, 2, "model")
    assert model.predicted_sd == 0 and model.predicted == model.search.fitness


CONFIG = (
    "[run]\npasses = 4\nseed = 3\nthreads = 1\n"
    '[exploration]\npopulation = 8\ngenerations = 2\nsteps = 100\nensemble = 1\nhedge = "sources"\n'
    '[estimation]\npopulation = 8\ngenerations = 3\nheader = 40\nmisfit_check = "restarts"\n'
    + parameters_toml(TWO_MASSES)
)


def test_a_misfit_run_hedges_records_where_it_explored_and_resumes_bit_for_bit(tmp_path):
    out, args = target_run(tmp_path, CONFIG, {"parameters": TRUTH, "model": WEAKER})
    rows = read_passes(out)
    assert HEDGE_COLUMNS[0] in rows[0] and rows[0]["estimate_status"] == "misfit"
    sources = [r["explored_from"] for r in rows]
    assert sources[:3] == ["estimate", "randomised", "model"]  # each tried after the misfit
    history = tuple(
        (s, math.nan if r["target_fell"] >= 0 else r["target_distance"])
        for s, r in zip(sources, rows)
    )
    misfit = rows[2]["estimate_status"] == "misfit"
    assert sources[3] == choose_source(history[:3], misfit)
    best = int(rows[-1]["best_pass"])
    walks = [h[1] for h in history]
    assert rows[-1]["best_target_distance"] == np.nanmax(walks) == walks[best - 1]
    assert "the hedge explored in the prior (domain randomisation) in pass 2" in "\n".join(
        misfit_section([out])
    )
    resumes_bit_for_bit(tmp_path, CONFIG, out, cuts=("written:2",), args=args)


def test_the_hedge_without_the_check_or_with_a_bad_value_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, '[exploration]\nhedge = "sources"\n')
    assert "hedge needs [estimation] misfit_check" in err
    err = refused_config(tmp_path, capsys, '[exploration]\nhedge = "always"\n')
    assert "hedge" in err and "sources" in err and "off" in err
