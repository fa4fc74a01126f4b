"""A finished run's kept results stand in for the run, and only for the run a benchmark asks for."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from eea.config import config_toml, from_dict, recorded_with
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.study.kept_results import KEPT, MANIFEST, keep, kept, robot_digest
from eea.study.one_run import ensure_baselines
from eea.study.random_targets import draw_targets, record_run
from tests.helpers import experiment
from tests.test_equal_trials import TINY

ROOT = Path(__file__).resolve().parents[1]


def _finished_run(tmp_path: Path, config) -> Path:
    """The benchmark's run of ``config`` against the first random target, with baselines."""
    problem, engine = Problem.build(config), make_engine("numpy", 1)
    spec = draw_targets(problem, 1, 2026)[0]
    run = record_run(tmp_path / "runs" / f"{spec.name}_s4", problem, spec, engine)
    ensure_baselines(run, config, spec, engine)
    return run


def test_a_kept_copy_is_the_run_for_the_same_config_and_for_no_other(tmp_path):
    config = from_dict(TINY)
    run, into = _finished_run(tmp_path, config), tmp_path / "kept"
    assert kept(into, run.name, config) is None  # nothing kept yet
    copy = keep(run, into)
    assert sorted(p.name for p in copy.iterdir()) == sorted([*KEPT, MANIFEST])
    assert kept(into, run.name, config) == copy
    assert all((copy / f).read_bytes() == (run / f).read_bytes() for f in KEPT)
    assert kept(into, run.name, config.replace("run", threads=2)) == copy  # changes no result
    for other in (
        config.replace("run", seed=5),
        config.replace("run", passes=3),  # a run of 2 passes is not one of 3
        config.replace("baselines", best_of=4),  # nor are 3 controllers 4
        config.replace("exploration", population=10),
        config.replace("estimation", generations=3),
    ):
        assert kept(into, run.name, other) is None
    (copy / MANIFEST).unlink()  # a copy interrupted before its last file
    assert kept(into, run.name, config) is None


def test_a_robot_file_is_known_by_its_bytes_not_its_path(tmp_path):
    # a copy kept on another machine names the robot file by that machine's path
    config = from_dict(TINY)
    copy = keep(_finished_run(tmp_path, config), tmp_path / "kept")
    model = (ROOT / "tests" / "data" / "crawler.xml").read_bytes()
    here, edited = tmp_path / "crawler.xml", tmp_path / "edited.xml"
    here.write_bytes(model)
    edited.write_bytes(model + b"\n")
    text = recorded_with(copy / "config.toml", "robot", mjcf="/elsewhere/crawler.xml")
    (copy / "config.toml").write_text(text)
    (copy / MANIFEST).write_text(json.dumps({"robot_sha256": robot_digest(str(here))}))
    assert kept(copy.parent, copy.name, config.replace("robot", mjcf=str(here))) == copy
    assert kept(copy.parent, copy.name, config.replace("robot", mjcf=str(edited))) is None
    assert kept(copy.parent, copy.name, config) is None  # the built-in robot is another
    assert robot_digest("") == "" and len(robot_digest(str(here))) == 64


def test_the_benchmark_takes_a_kept_run_instead_of_running_it_and_keeps_an_extended_one(tmp_path):
    bench = experiment("equal_trials")
    (tmp_path / "tiny.toml").write_text(config_toml(from_dict(TINY)))
    problem = Problem.build(from_dict(TINY))
    spec = draw_targets(problem, 1, 2026)[0]
    out, into = tmp_path / "out", tmp_path / "kept"
    job = [str(out), str(tmp_path / "tiny.toml"), 2, spec, 4, str(into)]
    first = Path(bench._job(tuple(job)))
    assert first == out / "runs" / f"{spec.name}_s4"
    curves = bench.curves(first, 2)
    shutil.rmtree(out)  # another sitting, without the run directories
    again = Path(bench._job(tuple(job)))
    assert again == into / first.name and not out.exists()  # nothing was run
    assert bench.curves(again, 2).keys() == curves.keys()
    assert all(np.array_equal(bench.curves(again, 2)[k], v) for k, v in curves.items())
    job[2] = 3  # more trials than kept: run anew (no run to extend here) and kept again
    third = Path(bench._job(tuple(job)))
    assert third == out / "runs" / first.name and len(read_passes(into / first.name)) == 3
    config3 = bench.with_trials(from_dict(TINY), 3).replace("run", seed=4)
    assert kept(into, first.name, config3) == into / first.name


def test_the_benchmark_runs_a_named_target_alone_and_refuses_no_target(tmp_path, monkeypatch):
    bench = experiment("equal_trials")
    monkeypatch.setitem(sys.modules, bench.__name__, bench)  # its jobs go to a process pool
    (tmp_path / "tiny.toml").write_text(config_toml(from_dict(TINY)))
    summary = tmp_path / "named.json"
    argv = ["equal_trials.py", "--out", str(tmp_path / "out"), "--config"]
    argv += [str(tmp_path / "tiny.toml"), "--seeds", "4", "--workers", "1", "--trials", "2"]
    named = ["--targets", "0", "--extra", "paper", "--summary", str(summary)]
    monkeypatch.setattr("sys.argv", argv + named)
    bench.main()
    doc = json.loads(summary.read_text())
    assert list(doc) == ["paper"] and doc["paper"]["runs"] == 1  # no random group
    assert [c["n"] for c in doc["paper"]["trials"]] == [1, 2]
    monkeypatch.setattr("sys.argv", [*argv, "--targets", "0"])
    with pytest.raises(SystemExit, match=r"^error: --targets must be an integer >= 0 \(0 with"):
        bench.main()


def test_a_kept_variant_run_is_the_benchmark_run_of_its_configuration(tmp_path, monkeypatch):
    bench, variant = experiment("equal_trials"), experiment("equal_trials_variant")
    other = from_dict(TINY).replace("exploration", population=10)  # another EEA
    (tmp_path / "tiny.toml").write_text(config_toml(from_dict(TINY)))
    (tmp_path / "other.toml").write_text(config_toml(other))
    spec = draw_targets(Problem.build(from_dict(TINY)), 1, 2026)[0]
    base = Path(bench._job((str(tmp_path / "base"), str(tmp_path / "tiny.toml"), 2, spec, 4, None)))
    into = tmp_path / "kept"
    job = (str(tmp_path / "var"), str(tmp_path / "other.toml"), 2, spec, 4, str(tmp_path / "base"))
    run = Path(variant._job((*job, str(into))))
    mine, theirs = (json.loads((r / "baselines.json").read_text()) for r in (run, base))
    for name in ("domain_randomisation", "no_estimation", "oracle"):  # the base's, as they were
        assert mine[name] == theirs[name]
    goal = read_passes(run)[-1]["target_distance"]
    assert mine["target_evolution"]["goal"] == goal != theirs["target_evolution"]["goal"]
    # the benchmark of the variant's configuration takes the copy and runs nothing
    again = bench._job((str(tmp_path / "out"), str(tmp_path / "other.toml"), 2, spec, 4, str(into)))
    assert Path(again) == into / run.name and not (tmp_path / "out").exists()
    assert (Path(again) / "passes.csv").read_bytes() == (run / "passes.csv").read_bytes()
    # a variant run made before, recording other best-of-N sizes (nothing lacked): kept
    # saying what it holds, and taken
    text = recorded_with(run / "config.toml", "baselines", best_of=7)
    (run / "config.toml").write_text(text)
    shutil.rmtree(into)
    assert Path(variant._job((*job, str(into)))) == run
    again = bench._job((str(tmp_path / "out"), str(tmp_path / "other.toml"), 2, spec, 4, str(into)))
    assert Path(again) == into / run.name and not (tmp_path / "out").exists()
    # main() keeps only variants of what no baseline uses (the trust settings): another
    # exploration's baselines are not the base's, refused in one line before any run
    argv = ["v", "--out", str(tmp_path / "v2"), "--base", str(tmp_path / "base"), "--config"]
    argv += [str(tmp_path / "other.toml"), "--targets", "1", "--seeds", "4", "--trials", "2"]
    monkeypatch.setattr("sys.argv", [*argv, "--keep", str(tmp_path / "k2")])
    refused = r"^error: --keep: random_2026_000_s4 of --base .*\(only trust_misfit"
    with pytest.raises(SystemExit, match=refused):
        variant.main()
    assert not (tmp_path / "v2").exists() and not (tmp_path / "k2").exists()
