"""The offline estimation benchmark: ``eea estimate`` on a run's recorded trials."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eea.cli import main
from eea.config import Config
from eea.runs.store import load_pass, read_passes
from eea.search.ga import evaluations_per_pass
from tests.helpers import tiny_run

TINY = (
    "[run]\npasses = 3\nseed = 3\nthreads = 1\n[exploration]\npopulation = 12\n"
    "generations = 3\nsteps = 80\n[estimation]\npopulation = 12\ngenerations = 4\n"
    'optimizer = "ga"\n'  # a run of the paper's GA, re-estimated by the multistart search
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return tiny_run(tmp_path_factory.mktemp("offline"), TINY)


def offline(capsys, *args: str) -> dict:
    assert main(["estimate", *args, "--json", "--threads", "1"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("p", [1, 2, 3])
def test_estimate_reproduces_the_runs_own_estimate_bit_for_bit(run, capsys, p):
    doc = offline(capsys, str(run), "--pass", str(p))
    row = read_passes(run)[p - 1]
    assert doc["fitness"] == row["estimation_fitness"]
    assert np.array_equal(doc["genome"], load_pass(run, p)["estimate"])
    for name, value in doc["parameters"].items():
        assert value == row[name]
    assert doc["evaluations"] == row["estimation_evaluations"]
    truth_keys = {f"mass_increase_{b}" for b in range(1, 10)} | {f"lag_{j}" for j in range(1, 9)}
    assert set(doc["errors"]) == truth_keys  # the run has a truth.toml
    assert doc["mean_mass_error"] == pytest.approx(
        np.mean([doc["errors"][f"mass_increase_{b}"] for b in range(1, 10)])
    )


def test_the_other_optimizer_is_deterministic_and_spends_its_budget(run, capsys):
    # pass 1 starts from the middle of every range
    a = offline(capsys, str(run), "--optimizer", "multistart", "--seed", "9", "--pass", "1")
    b = offline(capsys, str(run), "--optimizer", "multistart", "--seed", "9", "--pass", "1")
    c = offline(capsys, str(run), "--optimizer", "multistart", "--seed", "10", "--pass", "1")
    assert a["genome"] == b["genome"] and a["fitness"] == b["fitness"]
    assert a["genome"] != c["genome"]
    budget = evaluations_per_pass(12, 4, Config().ga)  # the GA's: 12 + 3 x 6 = 30
    assert a["evaluations"] == int(budget * 1.5)  # 45: multistart spends 1.5 times the GA's
    assert a["optimizer"] == "multistart"
    assert all(isinstance(a["parameters"][f"lag_{j}"], int) for j in range(1, 9))


def test_estimate_refuses_bad_input_in_one_line(run, capsys, tmp_path):
    for args, message in (
        (["--pass", "9"], "--pass must be in [1, 3]"),
        (["--seed", "-1"], "--seed must be in"),
    ):
        assert main(["estimate", str(run), *args]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as stop:  # argparse: an optimizer that does not exist
        main(["estimate", str(run), "--optimizer", "sgd"])
    assert stop.value.code == 2 and "invalid choice" in capsys.readouterr().err
    assert main(["estimate", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_bad_optimizer_in_a_config_is_one_line():
    from eea.config import from_dict
    from eea.errors import ConfigError

    with pytest.raises(
        ConfigError, match="optimizer must be one of ga, multistart, multistart_sparse, got 'sgd'$"
    ):
        from_dict({"estimation": {"optimizer": "sgd"}})


@pytest.mark.slow
@pytest.mark.parametrize("optimizer", ["multistart", "multistart_sparse"])
def test_a_resumed_run_carries_the_population_as_an_uninterrupted_one(tmp_path, optimizer):
    from tests.helpers import eea, killed_run

    cfg = tmp_path / "c.toml"
    cfg.write_text(TINY.replace('optimizer = "ga"', f'optimizer = "{optimizer}"'))
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert main(["run", "--out", str(whole), "--config", str(cfg), "--quiet"]) == 0
    killed_run("written:2", "--out", str(cut), "--config", str(cfg))
    assert eea("resume", str(cut), "--quiet").returncode == 0
    assert (cut / "passes.csv").read_bytes() == (whole / "passes.csv").read_bytes()


def test_chained_estimation_with_the_runs_settings_retraces_every_pass(run, capsys):
    doc = offline(capsys, str(run), "--chain")
    assert np.array_equal(doc["genome"], load_pass(run, 3)["estimate"])  # the run's chain
    assert [h["pass"] for h in doc["history"]] == [1, 2, 3]
    rows = read_passes(run)
    for h, row in zip(doc["history"], rows):
        assert h["fitness"] == row["estimation_fitness"]  # every pass retraced
        assert len(h["mass_errors"]) == 9 and h["mean_lag_error"] >= 0
    other = offline(capsys, str(run), "--chain", "--optimizer", "multistart")
    assert other["genome"] != doc["genome"]  # another search, another chain
