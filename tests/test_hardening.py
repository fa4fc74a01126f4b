"""Error paths that must leave nothing behind, flags that must not be silently ignored."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from eea.cli import main

TINY = (
    "[run]\npasses = 1\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 1\n"
    "steps = 30\n[estimation]\npopulation = 8\ngenerations = 1\n"
)


@pytest.fixture
def cfg(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return str(path)


@pytest.mark.parametrize(
    ("command", "message"),
    [
        ("", "--target-cmd must name a program"),
        ("no-such-robot-program-xyz --port 1", "program 'no-such-robot-program-xyz' not found"),
        ("robot 'unbalanced", "cannot be parsed"),
    ],
)
def test_bad_target_command_leaves_no_debris(tmp_path, cfg, capsys, command, message):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", cfg, "--target-cmd", command]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # nothing was created: the directory can be used right away
    assert main(["run", "--out", str(out), "--config", cfg, "--quiet"]) == 0


def test_target_and_target_cmd_together_are_refused(tmp_path, cfg, capsys):
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--config", cfg, "--target", "paper", "--target-cmd", "ls"]
    assert main(args) == 2
    assert "either --target or --target-cmd" in capsys.readouterr().err
    assert not out.exists()


def test_resume_refuses_a_target_command_for_a_simulated_run(tmp_path, cfg, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", cfg, "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert main(["resume", str(out), "--target-cmd", "eea target", "--quiet"]) == 2
    assert "this run's target is simulated" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_run_engine_flag_is_used(tmp_path, cfg):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", cfg, "--engine", "numpy", "--quiet"]) == 0
    assert json.loads((out / "run.json").read_text())["engine"] == "numpy"
    assert 'engine = "numpy"' in (out / "config.toml").read_text()


def test_resume_names_the_runs_engine_when_it_cannot_load(tmp_path, cfg, capsys, monkeypatch):
    from eea.rollout import c_engine

    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", cfg, "--engine", "numpy", "--quiet"]) == 0
    meta = json.loads((out / "run.json").read_text())
    meta["engine"] = "c"  # as if the run had been made where the compiled engine was built
    (out / "run.json").write_text(json.dumps(meta))
    monkeypatch.setattr(c_engine, "_load", lambda: (None, "the compiled engine was not built"))
    assert main(["resume", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "this run's engine 'c'" in err and "--engine c:" not in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


REPLICATE_TINY = TINY + "[baselines]\nno_estimation_trials = 1\ntarget_generations = 1\n"


@pytest.mark.slow
def test_replicate_fails_fast_in_one_line_and_resumes(tmp_path, capsys, monkeypatch):
    cfg = tmp_path / "rep.toml"
    cfg.write_text(REPLICATE_TINY)
    out = tmp_path / "rep"
    args = [
        "replicate",
        "--out",
        str(out),
        "--config",
        str(cfg),
        "--runs",
        "4",
        "--workers",
        "1",
        "--quiet",
        "--no-report",
    ]
    monkeypatch.setenv("EEA_FAULT", "exploration:1:1")  # every worker dies in its first pass
    assert main(args) == 2
    err = capsys.readouterr().err
    assert re.search(r"run \d \(.*run_00\d\) failed: its worker process died", err)
    assert "same command resumes" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (out / "run_003").exists()  # queued runs were cancelled, not run
    monkeypatch.delenv("EEA_FAULT")
    assert main(args) == 0
    assert all((out / f"run_00{i}" / "baselines.json").exists() for i in range(4))


@pytest.mark.slow
def test_a_damaged_baselines_file_is_one_line(tmp_path, capsys, monkeypatch):
    cfg = tmp_path / "rep.toml"
    cfg.write_text(REPLICATE_TINY)
    out = tmp_path / "rep"
    args = ["replicate", "--out", str(out), "--config", str(cfg), "--runs", "1", "--quiet"]
    args.append("--no-report")
    assert main(args) == 0
    (out / "run_000" / "baselines.json").write_text('{"no_estimation": ')
    assert main(["report", str(out), "--no-sensitivity"]) == 2
    err = capsys.readouterr().err
    assert "baselines.json' is damaged" in err and "Traceback" not in err


def test_atomic_writes_flush_the_directory(tmp_path, monkeypatch):
    import os
    import stat

    from eea.runs.store import atomic_write

    synced = []
    real = os.fsync

    def spy(fd):
        synced.append(stat.S_ISDIR(os.fstat(fd).st_mode))
        real(fd)

    monkeypatch.setattr(os, "fsync", spy)
    atomic_write(tmp_path / "trial.npz", b"data")
    assert synced == [False, True]  # the file, then the directory holding its new name


def test_a_replication_continues_after_a_new_config_field():
    from eea.config import Config, to_dict
    from eea.study.replicate import _same_config

    old = to_dict(Config())
    del old["exploration"]["cvar_fraction"]  # as written by an eea without that field
    assert _same_config(old, Config())
    old["run"]["passes"] = 3
    assert not _same_config(old, Config())
    assert not _same_config({"run": {"passes": "x"}}, Config())


def test_a_replication_continues_with_the_defaults_it_was_recorded_with():
    from eea.config import from_dict, to_dict, with_legacy
    from eea.errors import RunDirError
    from eea.study.replicate import continued_config

    asked = {"run": {"passes": 3}}  # the same sections, asked under eea 0.13 and now
    then = from_dict(with_legacy(asked, "0.13.0"))  # no trust rule then
    now = from_dict(asked)
    assert then.exploration.trust_misfit == 0.0 < now.exploration.trust_misfit
    found = to_dict(then)  # as eea 0.13 recorded it: every field it had named
    del found["exploration"]["trust_misfit"]
    found["exploration"]["trust_tolerance"] = 0.0
    assert continued_config(found, now, "0.13.0", None) is None  # no sections: refused
    assert continued_config(found, now, "0.13.0", asked) == (then, False)
    more = {"run": {"passes": 5}}
    config, extended = continued_config(found, from_dict(more), "0.13.0", more)
    assert extended and config == then.replace("run", passes=5)
    trusting = {"run": {"passes": 3}, "exploration": {"trust_misfit": 0.001}}
    assert continued_config(found, from_dict(trusting), "0.13.0", trusting) is None  # asked
    assert continued_config(found, now, "0.14.0", asked) is None  # recorded under today's
    with pytest.raises(RunDirError, match="fewer than"):
        continued_config(found, from_dict({"run": {"passes": 2}}), "0.13.0", {"run": {"passes": 2}})


@pytest.mark.slow
def test_the_same_replicate_command_continues_after_a_default_changed(tmp_path, capsys):
    cfg = tmp_path / "rep.toml"
    cfg.write_text(REPLICATE_TINY)
    out = tmp_path / "rep"
    args = ["replicate", "--out", str(out), "--config", str(cfg), "--runs", "1", "--quiet"]
    args.append("--no-report")
    assert main(args) == 0
    meta = json.loads((out / "replication.json").read_text())
    meta["eea"] = "0.13.0"  # as recorded by eea 0.13, whose default trusted nothing
    meta["config"]["exploration"]["trust_tolerance"] = 0.0  # its field, not today's
    del meta["config"]["exploration"]["trust_misfit"]
    for later in ("fall_height", "max_tilt"):  # the health rule came with eea 0.20
        del meta["config"]["robot"][later]
    (out / "replication.json").write_text(json.dumps(meta))
    kept = (out / "run_000" / "passes.csv").read_bytes()
    assert main(args) == 0, capsys.readouterr().err
    assert (out / "run_000" / "passes.csv").read_bytes() == kept
    meta["config"]["exploration"]["trust_tolerance"] = 0.5  # recorded otherwise: refused
    (out / "replication.json").write_text(json.dumps(meta))
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "trust_check = 'last'" in err and "eea 0.18.1 resumes" in err


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl(PR_SET_PDEATHSIG)")
def test_a_killed_replicate_takes_its_workers_with_it(tmp_path):
    import signal
    import subprocess
    import time

    cfg = tmp_path / "rep.toml"
    cfg.write_text(REPLICATE_TINY.replace("passes = 1\n", "passes = 50\n"))
    out = tmp_path / "rep"
    args = ["replicate", "--out", str(out), "--config", str(cfg), "--runs", "2", "--workers", "2"]
    driver = subprocess.Popen([sys.executable, "-m", "eea", *args, "--quiet"])
    try:
        deadline = time.monotonic() + 120
        while not (out / "run_001" / "passes.csv").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        children = Path(f"/proc/{driver.pid}/task/{driver.pid}/children").read_text().split()
        workers = [int(c) for c in children if "spawn_main" in _cmdline(int(c))]
        assert workers, "the driver has no worker processes"
        driver.send_signal(signal.SIGKILL)
        driver.wait()
        time.sleep(2.0)
        alive = [w for w in workers if Path(f"/proc/{w}").exists() and _state(w) != "Z"]
        assert not alive, f"workers {alive} outlived their killed driver"
    finally:
        driver.kill()


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[-1].split()[0]
    except OSError:
        return "Z"
