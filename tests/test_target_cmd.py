"""Target programs: the JSON protocol, and every way a robot driver can misbehave."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from eea.cli import main
from eea.config import recorded_with
from eea.errors import EeaError
from eea.runs.target_program import CommandTarget, TrialError, make_request, parse_request
from tests.helpers import eea

TINY = """
[run]
passes = 2
seed = 5
threads = 1
[exploration]
population = 8
generations = 2
steps = 40
[estimation]
population = 8
generations = 2
[trial]
timeout_s = {timeout}
retries = {retries}
"""

# A fake robot: trial 1 works (it is the simulated paper target); from trial FAIL_AT on it
# misbehaves in the way MODE says. A counter file numbers its calls.
ROBOT = """
import io, json, math, sys, time
from pathlib import Path
mode, counter, config, fail_at = sys.argv[1], Path(sys.argv[2]), sys.argv[3], int(sys.argv[4])
n = int(counter.read_text()) + 1 if counter.exists() else 1
counter.write_text(str(n))
request = sys.stdin.read()
if n >= fail_at:
    if mode == "hang":
        time.sleep(60)
    if mode == "exit":
        print("motor driver fault", file=sys.stderr)
        sys.exit(1)
    if mode == "garbage":
        print("{{not json")
        sys.exit(0)
from eea.cli import main
sys.stdin, out = io.StringIO(request), io.StringIO()
sys.stdout = out
main(["target", "--target", "paper", "--config", config])
sys.stdout = sys.__stdout__
doc = json.loads(out.getvalue())
if n >= fail_at:
    if mode == "nan":
        doc["sensors"][3][5] = float("nan")
    if mode == "shape":
        doc["sensors"] = doc["sensors"][:-1]
    if mode == "range":
        doc["sensors"][7][0] = 2.0
print(json.dumps(doc))
"""


@pytest.fixture
def setup(tmp_path):
    def make(mode: str, fail_at: int = 2, retries: int = 0) -> tuple[Path, str]:
        config = tmp_path / f"tiny-{mode}-{retries}.toml"
        # 5 s where the robot hangs (from its first trial on, so that no trial has to
        # answer within 5 s on a loaded machine); elsewhere room for a loaded machine to
        # start the robot program (a Python process importing MuJoCo)
        config.write_text(TINY.format(retries=retries, timeout=5.0 if mode == "hang" else 60.0))
        script = tmp_path / "robot.py"
        script.write_text(ROBOT)
        counter = tmp_path / f"count-{mode}-{retries}"
        cmd = f"{sys.executable} {script} {mode} {counter} {config} {fail_at}"
        return config, cmd

    return make


def test_request_documents_the_layout():
    req = make_request(np.linspace(-1, 1, 68), 100, 3)
    assert req["schema"] == "eea.trial/1" and req["steps"] == 100 and req["trial"] == 3
    assert req["sensors"] == ["T1", "T2", "T3", "T4", "A1", "A2", "A3", "A4"]
    layout = req["controller"]["layout"]
    assert [b["name"] for b in layout] == ["W_in", "w_b1", "W_rec", "W_out", "w_b2"]
    assert layout[-1]["stop"] == 68
    controller, steps = parse_request(json.loads(json.dumps(req)))
    np.testing.assert_array_equal(controller, np.linspace(-1, 1, 68))  # exact round trip
    assert steps == 100


def test_eea_target_answers_a_request_like_the_simulated_target(robot):
    from eea.rollout import make_engine
    from eea.runs.targets import SimulatedTarget, load_target

    controller = np.random.default_rng(0).uniform(-1, 1, 68)
    request = json.dumps(make_request(controller, 30, 1))
    done = eea("target", "--target", "paper", stdin=request)
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    expected = SimulatedTarget(robot, load_target("paper"), make_engine()).trial(controller, 30)
    np.testing.assert_array_equal(np.array(doc["sensors"]), expected.sensors)
    np.testing.assert_array_equal(np.array(doc["com"]), expected.com)


def test_eea_target_refuses_a_bad_request():
    done = eea("target", stdin='{"schema": "x"}')
    assert done.returncode == 2 and "schema 'eea.trial/1'" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize(
    ("mode", "message", "fail_at"),
    [
        ("hang", "timed out after 5 s", 1),
        ("exit", "exited with status 1: motor driver fault", 2),
        ("garbage", "malformed JSON", 2),
        ("nan", "NaN or infinite", 2),
        ("shape", "must have shape [40, 8], got [39, 8]", 2),
        ("range", "touch values (T1, T2, T3, T4) must lie in [0, 1]", 2),
    ],
)
@pytest.mark.slow
def test_a_failing_robot_stops_the_run_cleanly_keeping_what_it_had(
    tmp_path, setup, mode, message, fail_at
):
    config, cmd = setup(mode, fail_at)
    out = tmp_path / "run"
    result = eea("run", "--out", str(out), "--config", str(config), "--target-cmd", cmd)
    assert result.returncode == 2
    assert f"target trial {fail_at} failed" in result.stderr and message in result.stderr
    assert f"eea resume {out}" in result.stderr
    assert "Traceback" not in result.stderr
    # the passes before it and their trials are kept, checkpointed; nothing of the failed one
    kept = fail_at - 1
    assert (out / "pass_001.npz").exists() == (kept > 0)
    assert (out / "trials" / "trial_001.npz").exists() == (kept > 0)
    assert not (out / "trials" / f"trial_{fail_at:03d}.npz").exists()
    csv_file = out / "passes.csv"
    lines = csv_file.read_text().splitlines() if csv_file.exists() else []
    assert len(lines[1:]) == kept
    # the robot is repaired: resume finishes the run from where it stopped; the run's
    # recorded 5 s limit of the hanging robot is raised first (as a user would), so that
    # the repaired program's start (a Python process importing MuJoCo) need not fit in
    # 5 s on a loaded machine: no test depends on wall time
    if mode == "hang":
        recorded = out / "config.toml"
        recorded.write_text(recorded_with(recorded, "trial", timeout_s=60.0))
    _, fixed = setup("ok")
    resumed = eea("resume", str(out), "--target-cmd", fixed, "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    assert len(csv_file.read_text().splitlines()) == 3
    assert csv_file.read_text().splitlines()[1 : 1 + kept] == lines[1:]


def test_retries_recover_from_a_flaky_robot(tmp_path, setup):
    config, good = setup("ok", retries=1)
    flag = tmp_path / "failed-once"
    once = tmp_path / "once.py"  # fails its first call with status 3, then delegates
    once.write_text(
        "import subprocess, sys\nfrom pathlib import Path\n"
        f"flag = Path({str(flag)!r})\n"
        "data = sys.stdin.read()\n"
        "if not flag.exists():\n    flag.write_text('x')\n    sys.exit(3)\n"
        f"r = subprocess.run({good.split()!r}, input=data, text=True, capture_output=True)\n"
        "sys.stdout.write(r.stdout)\nsys.exit(r.returncode)\n"
    )
    out = tmp_path / "run"
    cmd = f"{sys.executable} {once}"
    result = eea("run", "--out", str(out), "--config", str(config), "--target-cmd", cmd, "--quiet")
    assert result.returncode == 0, result.stderr
    assert flag.exists()  # it did fail once, and the retry made up for it
    assert len((out / "passes.csv").read_text().splitlines()) == 3


def test_a_missing_program_is_reported(tmp_path):
    with pytest.raises(EeaError, match="program '/nonexistent/robot-driver' not found"):
        CommandTarget("/nonexistent/robot-driver --port 3")  # refused before any trial
    driver = tmp_path / "driver"
    driver.write_text("#!/bin/sh\nexit 0\n")
    driver.chmod(0o755)
    target = CommandTarget(f"{driver} --port 3")
    driver.unlink()  # the program vanishes between two trials
    with pytest.raises(TrialError, match="not found"):
        target.trial(np.zeros(68), 10)
    assert target.trials == 0
    assert main(["run", "--out", str(tmp_path / "r"), "--target-cmd", "", "--quiet"]) == 2
