"""The noisy-targets study: noise levels, and a run scored against its truth."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from eea.cli import main
from eea.config import from_dict
from eea.cycle.problem import Problem
from eea.runs.store import read_passes
from eea.runs.targets import load_target
from eea.study.noisy_targets import REALISTIC, noise_at, score_run, with_noise

TINY = (
    "[run]\npasses = 3\nseed = 2\nthreads = 1\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 80\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_levels_scale_the_realistic_noise():
    assert noise_at(0) is None and noise_at(1) == REALISTIC
    high = noise_at(3, seed=9)
    assert high.seed == 9 and high.sensor_sd == pytest.approx(0.06)
    assert high.touch_flip == pytest.approx(0.03) and high.start_qpos_sd == pytest.approx(0.006)
    assert high.parameters == (("geom_friction", "*", pytest.approx(0.15)),)
    assert noise_at(100).touch_flip == 0.5  # a flip rate past a half would invert the sensor


def _run(tmp_path, level: float):
    spec = with_noise(load_target("paper"), level)
    (tmp_path / "t.toml").write_text(spec.to_toml())
    (tmp_path / "c.toml").write_text(TINY)
    out = tmp_path / f"run{level:g}"
    args = ["run", "--out", str(out), "--config", str(tmp_path / "c.toml")]
    assert main([*args, "--target", str(tmp_path / "t.toml"), "--quiet"]) == 0
    problem = Problem.build(from_dict(tomllib.loads(TINY)))
    return out, problem


def test_a_noise_free_champion_walks_on_the_clean_target_what_it_recorded(tmp_path, engine):
    out, problem = _run(tmp_path, 0)
    scored = score_run(out, problem, engine)
    rows = read_passes(out)
    assert scored["champion_pass"] == int(rows[-1]["best_pass"])
    assert scored["champion_clean"] == pytest.approx(rows[-1]["best_target_distance"], abs=1e-9)
    assert scored["champion_checks"] == []  # no noise: nothing to check
    assert [p["champion"] for p in scored["passes"]] == [r["best_target_distance"] for r in rows]
    truth = load_target("paper").truth(problem.robot, problem.space)
    first = np.array([rows[0][n] for n in problem.space.names])
    mass = problem.space.is_mass
    expected = np.abs(first - truth)[mass].mean()
    assert scored["passes"][0]["mean_mass_error"] == pytest.approx(expected)


def test_a_noisy_champion_is_checked_on_fresh_trials(tmp_path, engine):
    out, problem = _run(tmp_path, 3)
    scored = score_run(out, problem, engine, checks=3)
    assert len(scored["champion_checks"]) == 3 and len(set(scored["champion_checks"])) == 3
    again = score_run(out, problem, engine, checks=3)  # the same measurement trials
    assert again["champion_checks"] == scored["champion_checks"]
    assert scored["champion_clean"] == again["champion_clean"]
