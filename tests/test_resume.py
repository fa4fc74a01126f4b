"""Runs survive SIGKILL anywhere: resumed, they end bit-identical to uninterrupted runs."""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from eea.cli import main
from eea.runs.checkpoint import NAME as CHECKPOINT
from tests.helpers import eea

pytestmark = pytest.mark.slow  # runs, kills and resumes real runs

TINY = """
[run]
passes = 3
seed = 11
threads = 2
[exploration]
population = 8
generations = 3
steps = 60
[estimation]
population = 8
generations = 3
"""


def snapshot(out: Path) -> dict[str, object]:
    """Every result of a run: passes.csv bytes and every array of every npz."""
    result: dict[str, object] = {"passes.csv": (out / "passes.csv").read_bytes()}
    for path in sorted(out.rglob("*.npz")):
        with np.load(path, allow_pickle=False) as data:
            result[str(path.relative_to(out))] = {k: data[k].copy() for k in data.files}
    return result


def assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    assert a["passes.csv"] == b["passes.csv"]
    for name in a:
        if name != "passes.csv":
            assert a[name].keys() == b[name].keys(), name
            for k in a[name]:
                np.testing.assert_array_equal(a[name][k], b[name][k], err_msg=f"{name}:{k}")


@pytest.fixture(scope="module")
def config_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cfg") / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory, config_file) -> dict:
    out = tmp_path_factory.mktemp("ref") / "run"
    assert main(["run", "--out", str(out), "--config", str(config_file), "--quiet"]) == 0
    return snapshot(out)


@pytest.mark.parametrize(
    "point",
    [
        "exploration:1:2",  # during the first exploration, before any target trial
        "estimation:2:2",  # during an estimation, after trial 2 is in the ledger
        "written:2",  # right after pass 2 is written and checkpointed
        "checkpoint:2",  # after pass 2's arrays and passes.csv row, before its checkpoint
        "write:pass_002.npz",  # in the middle of writing a pass's arrays
        "write:trial_003.npz",  # in the middle of writing a target trial to the ledger
        "write:passes.csv",  # in the middle of the very first write of passes.csv
    ],
)
def test_sigkill_anywhere_then_resume_gives_the_uninterrupted_results(
    tmp_path, config_file, reference, point
):
    out = tmp_path / "run"
    killed = eea(
        "run", "--out", str(out), "--config", str(config_file), "--quiet", env={"EEA_FAULT": point}
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    again = eea("run", "--out", str(out), "--config", str(config_file))
    assert again.returncode == 2 and "eea resume" in again.stderr
    if point == "write:passes.csv":  # killed before the first checkpoint: nothing to resume
        resumed = eea("resume", str(out))
        assert resumed.returncode == 2 and "before its first checkpoint" in resumed.stderr
        assert "Traceback" not in resumed.stderr
        return
    resumed = eea("resume", str(out))
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming" in resumed.stderr
    assert not list(out.rglob(".*.tmp"))  # partial writes cleaned up
    assert_same(snapshot(out), reference)


def test_resume_reuses_the_ledger_instead_of_repeating_trials(tmp_path, config_file, reference):
    log = tmp_path / "calls.log"
    robot = tmp_path / "robot.sh"
    robot.write_text(
        f"#!/bin/sh\necho call >> {log}\nexec {sys.executable} -m eea target "
        f"--target paper --config {config_file}\n"
    )
    robot.chmod(0o755)
    out = tmp_path / "run"
    killed = eea(
        "run",
        "--out",
        str(out),
        "--config",
        str(config_file),
        "--target-cmd",
        str(robot),
        "--quiet",
        env={"EEA_FAULT": "estimation:2:1"},
    )
    assert killed.returncode == -signal.SIGKILL
    assert log.read_text().count("call") == 2  # trials 1 and 2 were made
    resumed = eea("resume", str(out), "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    assert log.read_text().count("call") == 3  # only trial 3 was new: none repeated
    rows = (out / "passes.csv").read_text().splitlines()
    assert [r.split(",")[1] for r in rows[1:]] == ["1", "2", "3"]  # target_trials column
    assert len(list((out / "trials").glob("trial_*.npz"))) == 3
    # a program target through a real process boundary gives the very same results
    assert_same(snapshot(out), reference)


def test_a_finished_run_resumes_to_itself(tmp_path, config_file, reference):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(config_file), "--quiet"]) == 0
    assert main(["resume", str(out), "--quiet"]) == 0
    assert_same(snapshot(out), reference)


def test_damaged_and_foreign_checkpoints_are_refused(tmp_path, config_file):
    out = tmp_path / "run"
    assert (
        main(["run", "--out", str(out), "--config", str(config_file), "--quiet", "--passes", "1"])
        == 0
    )
    path = out / CHECKPOINT
    good = path.read_text()

    path.write_text(good[: len(good) // 2])  # truncated
    result = eea("resume", str(out))
    assert result.returncode == 2 and "is damaged" in result.stderr
    assert "Traceback" not in result.stderr

    doc = json.loads(good)
    doc["passes_done"] = 0  # edited without its checksum
    path.write_text(json.dumps(doc))
    result = eea("resume", str(out))
    assert result.returncode == 2 and "checksum mismatch" in result.stderr

    doc = json.loads(good)
    doc["format"] = 99
    path.write_text(json.dumps(doc))
    result = eea("resume", str(out))
    assert result.returncode == 2 and "format 99" in result.stderr

    path.write_text(good)
    (out / "pass_001.npz").write_bytes(b"garbage")
    result = eea("resume", str(out))
    assert result.returncode == 2 and "differs from what" in result.stderr

    result = eea("resume", str(tmp_path / "nowhere"))
    assert result.returncode == 2 and "does not exist" in result.stderr
