"""The uncertainty ensemble: the prior before the first estimate, then the estimate's spreads."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cli import main
from eea.config import load_config
from eea.cycle.ensemble import SPREAD_FLOOR, uncertainty_members
from eea.cycle.exploration import explore_pass
from eea.cycle.problem import Problem
from eea.robot.simparams import SimParams
from eea.rollout import make_engine
from eea.runs.checkpoint import row_spreads
from eea.runs.store import load_pass, read_passes
from tests.helpers import killed_run, refused_config, tiny_run

ANT = "examples/robots/ant/ant.toml"


@pytest.fixture(scope="module")
def ant():
    return Problem.build(load_config(ANT))  # five unknowns of four kinds


def _values(space, sims: SimParams) -> np.ndarray:
    """Each member's parameter values (K, p), in the estimation's units."""
    out = np.empty((len(sims), space.n_genes))
    cont = np.flatnonzero(~space.is_lag)
    out[:, cont] = sims.values - space.field_defaults
    for k, p in enumerate(space.parameters):
        if p.integer:
            out[:, k] = sims.lags[:, space.sensors.index(p.name)]
    return out


def test_before_any_estimate_the_members_span_the_prior(ant):
    space = ant.space
    default = SimParams.default(ant.robot, fields=space.fields)
    rng = np.random.default_rng(0)
    draws = [uncertainty_members(space, 5, default, None, None, rng) for _ in range(200)]
    for sims in draws[:3]:
        np.testing.assert_array_equal(sims.values[0], default.values[0])  # member 0 stays
        np.testing.assert_array_equal(sims.lags[0], default.lags[0])
    v = np.concatenate([_values(space, s)[1:] for s in draws])
    assert (v >= space.low - 1e-12).all() and (v <= space.high + 1e-12).all()
    share = (v - space.low) / (space.high - space.low)
    assert (np.abs(share.mean(axis=0) - 0.5) < 0.05).all()  # uniform over every range
    assert (np.abs(share.std(axis=0) - 12**-0.5) < 0.03).all()


@pytest.mark.parametrize("spread_share", [0.0, 0.1])
def test_afterwards_each_parameter_is_drawn_around_the_estimate_by_its_spread(ant, spread_share):
    space = ant.space
    mid = (space.low + space.high) / 2
    mid[space.is_lag] = np.round(mid[space.is_lag])
    estimate = space.simulators_of(mid[None])
    span = space.high - space.low
    spreads = spread_share * span
    rng = np.random.default_rng(1)
    draws = [uncertainty_members(space, 9, estimate, mid, spreads, rng) for _ in range(300)]
    v = np.concatenate([_values(space, s)[1:] for s in draws])
    expected = np.maximum(spreads, SPREAD_FLOOR * span)
    cont = ~space.is_lag
    assert (np.abs(v[:, cont].mean(axis=0) - mid[cont]) < 0.1 * expected[cont]).all()
    assert (np.abs(v[:, cont].std(axis=0) / expected[cont] - 1) < 0.06).all()
    lags = v[:, space.is_lag]
    assert (lags == np.round(lags)).all()
    if spread_share == 0:  # the floor: 0.2 steps of a 0-10 range rounds nearly always home
        assert (np.abs(lags - mid[space.is_lag]) <= 1).all()
    else:
        assert (lags != mid[space.is_lag]).mean() > 0.5


CONFIG = (
    "[run]\npasses = 3\nseed = 6\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    'steps = 60\nensemble = 3\nensemble_source = "uncertainty"\n'
    "[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_a_run_with_it_resumes_bit_for_bit(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    plain = tiny_run(tmp_path, CONFIG.replace("ensemble = 3", "ensemble = 1"), name="plain")
    assert (out / "passes.csv").read_bytes() != (plain / "passes.csv").read_bytes()
    # every pass predicts over members that differ: the prior in pass 1, spreads later
    assert all(r["predicted_sd"] > 0 for r in read_passes(out))
    assert all(r["predicted_sd"] == 0 for r in read_passes(plain))
    (tmp_path / "c.toml").write_text(CONFIG)
    half = tmp_path / "half"
    killed_run("written:2", "--out", str(half), "--config", str(tmp_path / "c.toml"))
    assert main(["resume", str(half), "--quiet"]) == 0
    assert (half / "passes.csv").read_bytes() == (out / "passes.csv").read_bytes()


def test_a_finished_runs_pass_is_explored_again_exactly_from_what_it_stored(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    problem = Problem.build(load_config(out / "config.toml"))
    rows, engine = read_passes(out), make_engine("auto", 1)
    first = explore_pass(problem, engine, 1, None, None, None)  # the prior, no estimate yet
    np.testing.assert_array_equal(first.controller, load_pass(out, 1)["controller"])
    for p in (2, 3):
        before = load_pass(out, p - 1)
        estimate, top = before["estimate"], before["top_estimates"]
        spreads = row_spreads(rows[p - 2])
        assert spreads is not None and (spreads > 0).any()
        again = explore_pass(problem, engine, p, estimate, top, spreads)
        np.testing.assert_array_equal(again.controller, load_pass(out, p)["controller"])
        assert again.predicted == rows[p - 1]["predicted_distance"]
        assert again.predicted_sd == rows[p - 1]["predicted_sd"] > 0
        loose = explore_pass(problem, engine, p, estimate, top, spreads * 3)
        assert loose.predicted_sd != again.predicted_sd  # the spreads are what it draws from


def test_with_no_floor_a_pinned_estimate_gives_members_equal_to_it(ant):
    space = ant.space
    mid = (space.low + space.high) / 2
    mid[space.is_lag] = np.round(mid[space.is_lag])
    estimate = space.simulators_of(mid[None])
    spreads = np.zeros(space.n_genes)
    spreads[0] = 0.1 * (space.high[0] - space.low[0])  # the torso's mass alone is loose
    rng = np.random.default_rng(2)
    sims = uncertainty_members(space, 6, estimate, mid, spreads, rng, floor=0.0)
    v = _values(space, sims)
    np.testing.assert_allclose(v[:, 1:], np.tile(mid[1:], (6, 1)), rtol=0, atol=1e-12)
    assert np.ptp(v[:, 0]) > 0  # the loose one is still drawn
    np.testing.assert_array_equal(sims.lags, np.tile(estimate.lags, (6, 1)))


@pytest.mark.parametrize("value", [-0.01, 1.5])
def test_a_spread_floor_out_of_range_is_refused(tmp_path, value, capsys):
    err = refused_config(tmp_path, capsys, f"[exploration]\nensemble_spread_floor = {value}\n")
    assert "ensemble_spread_floor" in err and "[0, 1]" in err
