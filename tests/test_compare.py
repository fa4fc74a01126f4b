"""Two replications side by side, the sensitivity command, and target evolution's curve."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eea.cli import main
from eea.outputs.plots import curve_at

pytestmark = pytest.mark.slow  # real runs end to end

TINY = """
[run]
passes = 2
[exploration]
population = 8
generations = 2
steps = 60
[estimation]
population = 8
generations = 2
[baselines]
no_estimation_trials = 1
target_generations = 2
noise_simulators = 2
"""
ROBUST = TINY.replace(
    "steps = 60",
    """steps = 60
ensemble = 3
ensemble_mass_sd = 0.1
ensemble_lag_jitter = 1
aggregate = 'cvar'""",
)


@pytest.fixture(scope="module")
def two_sides(tmp_path_factory):
    root = tmp_path_factory.mktemp("cmp")
    (root / "tiny.toml").write_text(TINY)
    (root / "robust.toml").write_text(ROBUST)
    common = ["--runs", "2", "--workers", "2", "--seed", "3", "--quiet"]
    assert (
        main(
            [
                "replicate",
                "--out",
                str(root / "a"),
                "--config",
                str(root / "tiny.toml"),
                *common,
                "--no-report",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "replicate",
                "--out",
                str(root / "b"),
                "--config",
                str(root / "robust.toml"),
                "--no-baselines",
                *common,
            ]
        )
        == 0
    )
    return root


def test_replication_without_baselines_records_predictions_and_time(two_sides):
    b = two_sides / "b"
    assert not (b / "run_000" / "baselines.json").exists()
    header = (b / "run_000" / "passes.csv").read_text().splitlines()[0].split(",")
    assert "predicted_distance" in header and "predicted_sd" in header
    timing = json.loads((b / "run_000" / "timing.json").read_text())
    assert timing["eea_s"] > 0 and "baselines_s" not in timing
    text = (b / "report.md").read_text()
    assert "target inside predicted ± 2 SD" in text and "sensitivity.png" in text
    assert (b / "sensitivity.png").stat().st_size > 1000


def test_compare_writes_goals_per_pass_and_wall_time(two_sides, capsys):
    out = two_sides / "cmp"
    assert main(["compare", str(two_sides / "a"), str(two_sides / "b"), "--out", str(out)]) == 0
    text = (out / "comparison.md").read_text()
    for part in (
        "## Goals",
        "## Per pass",
        "## Wall time",
        "from pass 5 on",
        "evolution on the target",
        "comparison.png",
    ):
        assert part in text
    assert (out / "comparison.png").stat().st_size > 1000
    rows = [line for line in text.splitlines() if line.startswith("| 1 |")]
    assert len(rows) == 1  # pass 1, both sides on one row


def test_compare_refuses_replications_without_common_seeds(two_sides, tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text(TINY)
    other = tmp_path / "c"
    assert (
        main(
            [
                "replicate",
                "--out",
                str(other),
                "--config",
                str(tmp_path / "tiny.toml"),
                "--runs",
                "1",
                "--seed",
                "99",
                "--no-baselines",
                "--no-report",
                "--quiet",
            ]
        )
        == 0
    )
    assert main(["compare", str(two_sides / "a"), str(other), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "share no run seed" in err and "Traceback" not in err


def test_sensitivity_command_table_json_and_errors(two_sides, capsys):
    run = str(two_sides / "a" / "run_000")
    assert main(["sensitivity", run, "--json", "--samples", "3"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc["passes"]) == {"1", "2"}
    assert set(doc["passes"]["1"]) == {"mass_1e-04", "mass_1e-03", "mass_1e-02", "lag_1"}
    assert main(["sensitivity", run, "--json", "--samples", "3"]) == 0
    assert json.loads(capsys.readouterr().out) == doc  # seeded: the same numbers again
    assert main(["sensitivity", run, "--pass", "2"]) == 0
    assert "lag_1" in capsys.readouterr().out
    for bad, msg in (
        (["--pass", "7"], "has no pass 7"),
        (["--samples", "1"], "--samples must be in [2, 100000]"),
    ):
        assert main(["sensitivity", run, *bad]) == 2
        err = capsys.readouterr().err
        assert msg in err and len(err.strip().splitlines()) == 1


def test_target_evolution_curve_is_read_trial_by_trial():
    curve = [(1, 0.5), (2, 0.5), (3, 1.5), (8, 2.0), (12, 3.0)]
    at = curve_at([curve], np.array([1, 2, 3, 5, 8, 11, 12]))
    assert at.tolist() == [[0.5, 0.5, 1.5, 1.5, 2.0, 2.0, 3.0]]
    assert np.isnan(curve_at([[(4, 1.0)]], np.array([2]))[0, 0])
