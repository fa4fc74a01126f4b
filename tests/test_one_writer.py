"""One writer per run, clean failures of the machine, clean stops by signal."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import eea.runs.store as store
from eea.cli import main
from eea.runs.lock import LOCK_NAME
from tests.helpers import eea

CONFIG = (
    "[run]\npasses = 4\nseed = 11\nthreads = 1\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 60\n[estimation]\npopulation = 8\ngenerations = 2\n"
)
HOLD = (
    "import sys, time\nfrom pathlib import Path\nfrom eea.runs.lock import acquire\n"
    "acquire(Path(sys.argv[1]), 'run directory')\nprint('held', flush=True)\ntime.sleep(120)\n"
)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of CONFIG: its passes.csv."""
    root = tmp_path_factory.mktemp("reference")
    (root / "c.toml").write_text(CONFIG)
    out = root / "run"
    assert main(["run", "--out", str(out), "--config", str(root / "c.toml"), "--quiet"]) == 0
    return (out / "passes.csv").read_bytes()


@pytest.fixture
def config_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(CONFIG)
    return path


def _started(tmp_path, config_file, passes: int = 1) -> Path:
    """A run of CONFIG stopped (SIGKILL) after ``passes`` passes."""
    out = tmp_path / "run"
    done = eea(
        "run",
        "--out",
        str(out),
        "--config",
        str(config_file),
        "--quiet",
        env={"EEA_FAULT": f"written:{passes}"},
    )
    assert done.returncode == -signal.SIGKILL, done.stderr
    return out


def _wait_for(predicate, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)


def test_a_second_resume_is_refused_while_the_first_writes(tmp_path, config_file, reference):
    out = _started(tmp_path, config_file)
    first = subprocess.Popen(
        [sys.executable, "-m", "eea", "resume", str(out), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _wait_for(lambda: str(first.pid) in _lock_text(out))
        os.kill(first.pid, signal.SIGSTOP)  # the first writer holds the lock, frozen
        second = eea("resume", str(out), "--quiet")
        assert second.returncode == 2
        line = second.stderr.strip()
        assert len(line.splitlines()) == 1 and "Traceback" not in line
        assert f"is in use by process {first.pid} (eea resume" in line
    finally:
        os.kill(first.pid, signal.SIGCONT)
    assert first.wait() == 0, first.stderr.read()
    assert (out / "passes.csv").read_bytes() == reference  # the second wrote nothing
    assert not (out / LOCK_NAME).exists()  # a finished run holds no lock file


def test_a_killed_holder_never_blocks(tmp_path, config_file, reference):
    out = _started(tmp_path, config_file)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True
    )
    assert holder.stdout.readline().strip() == "held"
    refused = eea("resume", str(out), "--quiet")
    assert refused.returncode == 2 and f"in use by process {holder.pid}" in refused.stderr
    holder.kill()
    holder.wait()
    assert (out / LOCK_NAME).exists()  # left behind by the killed holder, and harmless:
    done = eea("resume", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (out / "passes.csv").read_bytes() == reference


def test_a_replicate_and_a_resume_of_its_run_do_not_both_write(tmp_path):
    (tmp_path / "c.toml").write_text(CONFIG.replace("passes = 4", "passes = 30"))
    rep = tmp_path / "rep"
    args = [
        "--out",
        str(rep),
        "--runs",
        "1",
        "--workers",
        "1",
        "--config",
        str(tmp_path / "c.toml"),
    ]
    driver = subprocess.Popen(
        [sys.executable, "-m", "eea", "replicate", *args, "--no-baselines", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    run = rep / "run_000"
    try:
        _wait_for(lambda: (run / "checkpoint.json").exists() and _lock_text(run))
        worker = int(_lock_text(run).split()[0])
        os.killpg(driver.pid, signal.SIGSTOP)  # driver and worker frozen, locks held
        refused = eea("resume", str(run), "--quiet")
        assert refused.returncode == 2
        assert f"run directory {str(run)!r} is in use by process {worker}" in refused.stderr
        again = eea("replicate", *args, "--no-baselines", "--quiet")
        assert again.returncode == 2
        assert f"replication directory {str(rep)!r} is in use by process {driver.pid}" in (
            again.stderr
        )
    finally:
        os.killpg(driver.pid, signal.SIGCONT)
        os.killpg(driver.pid, signal.SIGKILL)
        driver.wait()


def _lock_text(path: Path) -> str:
    try:
        return (path / LOCK_NAME).read_text()
    except OSError:
        return ""


@pytest.mark.parametrize(
    ("name", "nth"), [("pass_002.npz", 1), ("trial_003.npz", 1), ("checkpoint.json", 3)]
)
def test_a_failed_write_is_one_line_and_the_run_resumes(
    tmp_path, config_file, reference, capsys, monkeypatch, name, nth
):
    real = os.replace
    seen = []

    def full(src, dst):  # the disk fills up at the nth write of that file
        if Path(dst).name == name:
            seen.append(dst)
            if len(seen) == nth:
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(src, dst)

    out = tmp_path / "run"
    monkeypatch.setattr(store.os, "replace", full)
    assert main(["run", "--out", str(out), "--config", str(config_file), "--quiet"]) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"eea: error: cannot write '{out}")
    assert f"{name}': No space left on device (errno 28)" in err
    assert f"continue with eea resume {out}" in err
    assert not list(out.rglob("*.tmp"))  # the half-made file is gone, the old ones kept
    monkeypatch.setattr(store.os, "replace", real)
    assert main(["resume", str(out), "--quiet"]) == 0
    assert (out / "passes.csv").read_bytes() == reference


def test_a_read_only_directory_is_one_line(tmp_path, config_file, capsys, monkeypatch):
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(store.tempfile, "mkstemp", read_only)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(config_file), "--quiet"]) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Read-only file system (errno 30)" in err


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_run_in_one_line_and_it_resumes(
    tmp_path, config_file, reference, sig, status
):
    out = tmp_path / "run"
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "eea",
            "run",
            "--out",
            str(out),
            "--config",
            str(config_file),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell's background job inherits SIGINT ignored, and Python then leaves it so.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    _wait_for(lambda: (out / "pass_001.npz").exists())
    run.send_signal(sig)
    assert run.wait() == status
    line = run.stderr.read().strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert line.startswith("eea: stopped by") and line.endswith(f"continue with eea resume {out}")
    assert "are checkpointed" in line or "no pass was finished yet" in line
    done = eea("resume", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (out / "passes.csv").read_bytes() == reference
