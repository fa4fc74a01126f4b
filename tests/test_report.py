"""The report: claims on synthetic runs with known answers, figures from a real replication,
and a stopped replication resuming without redoing finished runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from eea.cli import main
from eea.config import config_toml, from_dict
from eea.outputs.claims import claims
from eea.outputs.report import inside_band, write_report
from eea.runs.store import PASS_COLUMNS, write_pass_npz, write_passes_csv
from eea.runs.targets import load_target
from eea.study.replication import load_replication
from eea.study.stats import welch

TRUTH = load_target("paper")
TRUE_INC = TRUTH.masses - np.array([5.0] + [1.0] * 8)


def synthetic_run(
    path: Path, sim: list[float], target: list[float], lag_error: int, mass_error: float
) -> None:
    """A run directory written by hand: known distances, lags off by lag_error."""
    path.mkdir(parents=True)
    passes = len(sim)
    (path / "config.toml").write_text(config_toml(from_dict({"run": {"passes": passes}})))
    (path / "truth.toml").write_text(TRUTH.to_toml())
    lines = []
    for i in range(passes):
        row = {c: "0" for c in PASS_COLUMNS}
        row.update(
            {
                "pass": str(i + 1),
                "target_trials": str(i + 1),
                "sim_distance": repr(sim[i]),
                "target_distance": repr(target[i]),
            }
        )
        for b in range(9):
            row[f"mass_increase_{b + 1}"] = repr(float(TRUE_INC[b] + mass_error))
        for j in range(8):
            row[f"lag_{j + 1}"] = str(int(TRUTH.lags[j]) + (lag_error if i == 0 else 0))
        lines.append([row[c] for c in PASS_COLUMNS])
        com = np.zeros((11, 3))
        com[:, 0] = np.linspace(0, sim[i], 11)
        write_pass_npz(path, i + 1, {"sim_com": com, "target_com": com * 0.5})
    write_passes_csv(path, lines)


@pytest.fixture
def synthetic(tmp_path) -> Path:
    rng = np.random.default_rng(0)
    for r in range(5):
        sim = [float(x) for x in 10 + rng.normal(0, 0.5, 4)]
        target = [float(1.0 + rng.normal(0, 0.5))] + [
            float(s + rng.normal(0, 0.5)) for s in sim[1:]
        ]
        synthetic_run(tmp_path / f"run_{r:03d}", sim, target, lag_error=3, mass_error=0.1)
    return tmp_path


def test_claims_on_synthetic_runs_with_known_answers(synthetic):
    rep = load_replication(synthetic)
    assert rep.sim.shape == (5, 4)
    rows = {c[0]: c for c in claims(rep)}
    lag = rows["Lags converge to the true values in all runs"]
    assert "100% of runs x sensors within 1 step at pass 4 (pass 1: 0%)" in lag[2]
    assert lag[3] == "yes"
    masses = rows["Masses converge less well than lags"]
    assert "masses 0.10 kg" in masses[2] and "lags 0.00 steps" in masses[2]
    first = rows["Pass 1: the target travels about 50% less than in simulation"]
    _, p1 = welch(rep.sim[:, 0], rep.target[:, 0])
    ratio = rep.target[:, 0].mean() / rep.sim[:, 0].mean()
    assert ratio < 0.2
    assert f"Welch p = {p1:.1e}" in first[2]
    assert first[1] == "target / sim in [0.35, 0.65] and Welch p < 0.05"
    assert first[3] == f"differs (ratio {ratio:.2f})"  # a 90% drop is not "about 50%"
    later = rows["From about pass 5 on: no significant difference between sim and target"]
    assert "first such pass: 2" in later[2] and later[3] == "yes"
    assert "<= 6" in later[1]


def test_pass_one_claim_holds_inside_its_band(tmp_path):
    rng = np.random.default_rng(1)
    for r in range(4):
        sim = [float(10 + rng.normal(0, 0.3)), 10.0]
        synthetic_run(tmp_path / f"run_{r:03d}", sim, [sim[0] * 0.5, 9.0], 0, 0.0)
    rows = {c[0]: c for c in claims(load_replication(tmp_path))}
    assert rows["Pass 1: the target travels about 50% less than in simulation"][3] == "yes"


def test_the_band_share_leaves_out_passes_without_a_spread():
    target = np.array([[1.0, 5.0, 3.0], [2.0, 5.0, 3.0], [3.0, 9.0, 3.0]])
    predicted = np.array([[1.1, 5.0, 3.0], [2.5, 4.0, 3.0], [3.0, 5.0, 3.0]])
    # pass 1: two runs with a spread, one inside (0.1 <= 0.2) and one outside (0.5 > 0.2);
    # the third run was explored in one simulator (trusted) and walked exactly as predicted
    sd = np.array([[0.1, 1.0, 0.0], [0.1, 1.0, 0.0], [0.0, 1.0, 0.0]])
    share = inside_band(target, predicted, sd)
    assert share[0] == 0.5  # not 2/3: the exact trusted pass is not evidence for the band
    assert share[1] == 2 / 3  # 0, 1 inside; 4 > 2 outside
    assert np.isnan(share[2])  # no spread anywhere: nothing to say


def test_report_of_a_single_run_directory(tmp_path):
    synthetic_run(tmp_path / "one", [5.0, 6.0], [1.0, 5.5], lag_error=0, mass_error=0.0)
    report = write_report(tmp_path / "one")
    text = report.read_text()
    assert "1 runs x 2 passes" in text and "one run: no test possible" in text
    for fig in ("figure4.png", "figure5.png", "figure6.png"):
        assert (tmp_path / "one" / fig).stat().st_size > 1000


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
best_of = 2
"""


@pytest.mark.slow
def test_tiny_replication_reports_everything_and_resumes_without_redoing(tmp_path, monkeypatch):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    out = tmp_path / "rep"
    args = [
        "replicate",
        "--out",
        str(out),
        "--runs",
        "2",
        "--workers",
        "2",
        "--config",
        str(cfg),
        "--seed",
        "3",
        "--quiet",
    ]
    assert main(args) == 0
    text = (out / "report.md").read_text()
    for part in (
        "## Claims of the paper",
        "## Per pass",
        "## Baselines",
        "figure4.png",
        "figure5.png",
        "figure6.png",
        "baselines.png",
        "no estimation",
        "target evolution",
        "noise injection",
        "random prior",
        "## At equal target trials",
        "domain randomisation (p; EEA ahead?)",
        "oracle (exploration in the truth) (p; EEA ahead?)",
    ):
        assert part in text
    for fig in ("figure4.png", "figure5.png", "figure6.png", "baselines.png", "equal_trials.png"):
        assert (out / fig).stat().st_size > 1000
    seeds = [
        json.loads((out / f"run_00{i}" / "baselines.json").read_text())["seed"] for i in (0, 1)
    ]
    assert seeds[0] != seeds[1]
    first = {p: p.stat().st_mtime_ns for p in (out / "run_000").rglob("*") if p.is_file()}
    finished_csv = (out / "run_001" / "passes.csv").read_bytes()
    # run 1 again, killed right after its first pass was written: pass 1 is kept
    import shutil

    shutil.rmtree(out / "run_001")
    monkeypatch.setenv("EEA_FAULT", "written:1")
    assert main(args) == 2  # the killed worker fails the replication, in one line
    monkeypatch.delenv("EEA_FAULT")
    kept = out / "run_001" / "pass_001.npz"
    assert kept.exists() and not (out / "run_001" / "pass_002.npz").exists()
    kept_at = kept.stat().st_mtime_ns
    assert main(args) == 0
    assert kept.stat().st_mtime_ns == kept_at  # resumed: only the missing pass computed
    again = {p: p.stat().st_mtime_ns for p in (out / "run_000").rglob("*") if p.is_file()}
    assert again == first  # the finished run was not touched
    assert (out / "run_001" / "passes.csv").read_bytes() == finished_csv  # same results
    more = [*args]
    more[more.index("--runs") + 1] = "3"
    assert main(more) == 0  # one more run: the first two are kept as they are
    assert {p: p.stat().st_mtime_ns for p in (out / "run_000").rglob("*") if p.is_file()} == first
    assert (out / "run_002" / "baselines.json").exists()
    assert json.loads((out / "replication.json").read_text())["runs"] == 3
    other = [*args]
    other[other.index("--seed") + 1] = "4"
    assert main(other) == 2  # another seed into the same directory is refused


def test_report_refuses_what_it_cannot_read(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "holds no finished pass" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2
    (tmp_path / "x").write_text("file")
    assert main(["replicate", "--out", str(tmp_path), "--runs", "0"]) == 2


def test_report_of_a_run_without_hidden_truth(tmp_path):
    # a real robot (--target-cmd) has no truth.toml: the report says so instead of failing
    synthetic_run(tmp_path / "robot", [5.0, 6.0], [1.0, 5.5], lag_error=0, mass_error=0.0)
    (tmp_path / "robot" / "truth.toml").unlink()
    text = write_report(tmp_path / "robot").read_text()
    assert "this target has no truth" in text and "| 1 | 1 |" in text
