"""[trial] retests: a controller that may be the champion is tried again; the champion is
the farthest mean, and every retest is a counted target trial the estimation uses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from eea.cli import main
from eea.config import load_config
from eea.cycle.champion import spread, worth_retesting
from eea.cycle.estimation import repeat_fitness
from eea.cycle.problem import Problem
from eea.runs.ledger import Ledger
from eea.runs.store import load_pass, read_passes, trials_through
from eea.runs.targets import parse_target
from tests.helpers import killed_run

TABLE1 = {
    "masses": [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4],
    "lags": [15, 7, 19, 4, 10, 5, 18, 16],
    "noise": {"seed": 1, "sensor_sd": 0.06, "touch_flip": 0.03, "start_qpos_sd": 0.006},
}
CONFIG = (
    "[run]\npasses = 4\nseed = 8\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    'steps = 80\n[estimation]\npopulation = 8\ngenerations = 2\noptimizer = "ga"\n'
    "[trial]\nretests = 2\n"
)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("retests")
    (root / "noisy.toml").write_text(parse_target({"target": TABLE1}, "t").to_toml())
    (root / "c.toml").write_text(CONFIG)
    return root


@pytest.fixture(scope="module")
def run(files):
    out = files / "run"
    args = ["--config", str(files / "c.toml"), "--target", str(files / "noisy.toml")]
    assert main(["run", "--out", str(out), *args, "--quiet"]) == 0
    return out


def test_spread_and_the_retest_rule():
    assert spread([2.0]) == (2.0, 0.0) and spread([1.0, 3.0]) == (2.0, pytest.approx(2**0.5))
    assert all(math.isnan(v) for v in spread([1.0, math.nan]))
    assert worth_retesting(math.nan, 0, 0.3) and not worth_retesting(math.nan, 0, math.nan)
    assert worth_retesting(1.0, 2, 1.5) and not worth_retesting(1.0, 2, 1.0)


def test_a_pass_that_may_lead_is_retested_and_the_champion_is_the_farthest_mean(run, files):
    problem = Problem.build(load_config(files / "c.toml"))
    rows = read_passes(run)
    ledger = Ledger(run)
    assert ledger.count() == int(rows[-1]["target_trials"])
    spent, best, best_pass, means = 0, math.nan, 0, {}
    for row in rows:
        p = int(row["pass"])
        first = ledger.read(spent + 1)[0]
        assert np.array_equal(first.controller, load_pass(run, p)["controller"])
        assert first.distance == row["target_distance"]
        n = int(row["target_trials"]) - spent
        assert n == (3 if worth_retesting(best, best_pass, first.distance) else 1)
        trials = [ledger.read(spent + k)[0] for k in range(1, n + 1)]
        assert all(np.array_equal(t.controller, first.controller) for t in trials)
        means[p] = spread([t.distance for t in trials])
        if n == 3:
            assert len({t.distance for t in trials}) == 3  # a noisy target: three draws
        if means[p][0] > best or best_pass == 0:
            best, best_pass = means[p][0], p
        assert int(row["best_pass"]) == best_pass and row["best_target_distance"] == best
        assert row["best_target_sd"] == means[best_pass][1]
        assert row["best_target_trials"] == (3 if means[best_pass][1] > 0 else 1)
        if n == 3:  # the target's fit to itself, from this pass's three trials
            assert row["repeat_fitness"] == repeat_fitness(problem, trials) < 1
        else:
            assert math.isnan(row["repeat_fitness"])
        spent = int(row["target_trials"])
    assert spent > len(rows)  # at least pass 1 was retested


def test_a_killed_run_with_retests_resumes_to_the_same_passes(files, run):
    out = files / "half"
    args = ["--config", str(files / "c.toml"), "--target", str(files / "noisy.toml")]
    killed_run("written:2", "--out", str(out), *args)
    assert main(["resume", str(out), "--quiet"]) == 0
    assert (out / "passes.csv").read_bytes() == (run / "passes.csv").read_bytes()


def test_eea_estimate_sees_every_trial_of_the_passes_including_retests(run, capsys):
    for p in (1, 3):
        assert main(["estimate", str(run), "--pass", str(p), "--json", "--threads", "1"]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["fitness"] == read_passes(run)[p - 1]["estimation_fitness"]
        assert np.array_equal(doc["genome"], load_pass(run, p)["estimate"])
    assert trials_through(run, 0) == 0 and trials_through(run, 1) == 3


def test_bad_retests_are_refused_in_one_line(tmp_path, capsys):
    (tmp_path / "c.toml").write_text("[trial]\nretests = -1\n")
    assert main(["run", "--out", str(tmp_path / "r"), "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "retests" in err and "[0, 100]" in err


def test_a_deterministic_target_reproduces_itself_exactly(tmp_path):
    (tmp_path / "c.toml").write_text(CONFIG.replace("passes = 4", "passes = 2"))
    out = tmp_path / "run"
    args = ["--config", str(tmp_path / "c.toml"), "--target", "paper", "--quiet"]
    assert main(["run", "--out", str(out), *args]) == 0
    first = read_passes(out)[0]
    assert first["target_trials"] == 3 and first["repeat_fitness"] == 1.0
    assert first["best_target_sd"] == 0.0  # three identical walks
