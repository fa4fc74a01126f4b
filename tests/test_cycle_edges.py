"""Edges of the cycle: early stops, a finished run resumed, engines with substeps, another
engine on resume, and a ledger that does not match its run."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cli import main
from eea.cycle.trial import Recording
from eea.robot.build import build_robot
from eea.robot.simparams import SimParams
from eea.robot.spec import RobotSpec
from eea.rollout import CEngine, NumpyEngine, load_error
from eea.runs.ledger import Ledger
from eea.runs.store import TEXT_COLUMNS
from tests.helpers import eea, killed_run

TINY = (
    "[run]\npasses = 4\nseed = 6\nthreads = 1\n{run}\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 60\n[estimation]\npopulation = 8\ngenerations = 2\n"
)
needs_c = pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")


def write(tmp_path, run: str = "") -> str:
    path = tmp_path / "c.toml"
    path.write_text(TINY.format(run=run))
    return str(path)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A 4-pass run without early stops: the passes an early-stopped run must begin with."""
    root = tmp_path_factory.mktemp("ref")
    assert main(["run", "--out", str(root / "run"), "--config", write(root), "--quiet"]) == 0
    return (root / "run" / "passes.csv").read_text().splitlines()


def _stops_at(ok: list[bool]) -> int:
    """Passes a run makes when it stops after the first pass where ``ok`` holds."""
    return next((i + 1 for i, x in enumerate(ok) if x), len(ok))


def _rows(lines: list[str]) -> list[dict]:
    """passes.csv lines parsed as read_passes parses them (estimate_status stays a word)."""
    head = lines[0].split(",")
    return [
        {k: v if k in TEXT_COLUMNS else float(v) for k, v in zip(head, r.split(","))}
        for r in lines[1:]
    ]


def test_transfer_tolerance_stops_once_target_matches_sim(tmp_path, reference):
    ref = _rows(reference)
    gaps = [abs(r["target_distance"] - r["sim_distance"]) / abs(r["sim_distance"]) for r in ref]
    tolerance = float(np.median(gaps))  # some pass transfers within it, some do not
    out = tmp_path / "run"
    cfg = write(tmp_path, f"transfer_tolerance = {tolerance!r}")
    assert main(["run", "--out", str(out), "--config", cfg, "--quiet"]) == 0
    rows = (out / "passes.csv").read_text().splitlines()
    n = _stops_at([g <= tolerance for g in gaps])
    assert n < 4 and rows == reference[: n + 1]  # the same passes, up to the first success
    assert main(["resume", str(out), "--quiet"]) == 0  # a finished run stays finished
    assert (out / "passes.csv").read_text().splitlines() == rows


def test_stall_passes_stops_when_estimation_stops_improving(tmp_path, reference):
    ref = _rows(reference)
    fitness = [r["estimation_fitness"] for r in ref]
    stalled = [False] + [fitness[i] <= max(fitness[:i]) for i in range(1, len(fitness))]
    out = tmp_path / "run"
    cfg = write(tmp_path, "stall_passes = 1")
    assert main(["run", "--out", str(out), "--config", cfg, "--quiet"]) == 0
    n = _stops_at(stalled)
    assert n < 4  # seed 6 stalls at pass 2, so the stop is exercised
    assert (out / "passes.csv").read_text().splitlines() == reference[: n + 1]


@needs_c
def test_engines_agree_with_substeps():
    robot = build_robot(RobotSpec(substeps=3, timestep=0.004))
    rng = np.random.default_rng(2)
    params = SimParams(robot.default_masses + rng.uniform(0, 1, (4, 9)), rng.integers(0, 5, (4, 8)))
    controllers = rng.uniform(-1, 1, (4, 68))
    a = NumpyEngine(1).rollout(robot, params, controllers, 50)
    b = CEngine(1).rollout(robot, params, controllers, 50)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9)
    np.testing.assert_allclose(a.sensors, b.sensors, atol=1e-9)
    assert np.abs(a.com[:, -1] - a.com[:, 0]).max() > 1e-3  # it moved: the test can fail


@needs_c
def test_resume_on_another_engine(tmp_path):
    out = tmp_path / "run"
    cfg = write(tmp_path)
    killed_run("written:2", "--out", str(out), "--config", cfg, "--passes", "3", "--engine", "c")
    before = (out / "passes.csv").read_text().splitlines()
    assert len(before) == 3  # header and passes 1-2
    done = eea("resume", str(out), "--engine", "numpy")
    assert done.returncode == 0, done.stderr
    assert "engine numpy" in done.stderr
    after = (out / "passes.csv").read_text().splitlines()
    assert after[:3] == before and len(after) == 4  # passes 1-2 kept, pass 3 on NumPy


def test_a_ledger_that_does_not_match_its_run_is_refused(tmp_path):
    out = tmp_path / "run"
    cfg = write(tmp_path)
    # killed with trial 2 in the ledger and pass 2 not yet written
    killed_run("estimation:2:1", "--out", str(out), "--config", cfg, "--passes", "2")
    ledger = Ledger(out)
    recording, steps = ledger.read(2)
    other = Recording(recording.controller[::-1].copy(), recording.sensors, recording.com)
    ledger.path(2).unlink()
    ledger.write(2, other, steps)  # a trial of another controller under pass 2's number
    done = eea("resume", str(out), "--quiet")
    assert done.returncode == 2
    assert "made with another controller" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1
