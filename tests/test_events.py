"""Targets that change mid-run: an event happens at its trial, on every route to the target."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from eea.cli import main
from eea.config import Config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, parse_target, read_truth
from tests.helpers import killed_run

MASSES = {"masses": [5.5] + [1.2] * 8, "lags": [1, 0, 2, 0, 0, 1, 0, 0]}
DEAD_KNEE = {"after_trial": 2, "kind": "actuator_gain", "actuator": "knee_left", "value": 0.0}
STUCK_FOOT = {"after_trial": 3, "kind": "sensor_stuck", "sensor": "T2", "value": 1}


def _target(*events):
    return parse_target({"target": {**MASSES, "events": list(events)}}, "damaged")


def test_an_event_changes_the_target_from_the_trial_after_it_and_not_before():
    problem = Problem.build(Config())
    engine = make_engine("auto", 1)
    spec = _target(DEAD_KNEE, STUCK_FOOT)
    intact = parse_target({"target": MASSES}, "intact")
    controller = np.random.default_rng(1).uniform(-1, 1, problem.robot.shape.weights)
    damaged, healthy = (
        SimulatedTarget(problem.robot, spec, engine),
        SimulatedTarget(problem.robot, intact, engine),
    )
    trials = [(damaged.trial(controller, 120), healthy.trial(controller, 120)) for _ in range(4)]
    for k, (d, h) in enumerate(trials, start=1):
        same = np.array_equal(d.sensors, h.sensors) and np.array_equal(d.com, h.com)
        assert same == (k <= 2)  # trials 1-2 before the knee died
    t2 = problem.robot.wiring.sensor_names.index("T2")
    assert not (trials[2][0].sensors[:, t2] == 1).all()  # trial 3: the foot not stuck yet
    assert (trials[3][0].sensors[1:, t2] == 1).all()  # trial 4: stuck at 1 (after its lag)
    sim = spec.simulator(problem.robot, 3)
    column = sim.fields.index(next(f for f in sim.fields if f.name == "knee_left"))
    assert (
        sim.values[0, column] == 0.0 and spec.simulator(problem.robot, 2).values[0, column] == 1.0
    )


CONFIG = (
    "[run]\npasses = 4\nseed = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 60\nensemble = 1\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_a_resumed_run_and_a_target_program_see_each_event_at_its_trial(tmp_path):
    target = tmp_path / "t.toml"
    target.write_text(_target(DEAD_KNEE, STUCK_FOOT).to_toml())
    assert read_truth_like(target).events == _target(DEAD_KNEE, STUCK_FOOT).events
    (tmp_path / "c.toml").write_text(CONFIG)
    out = tmp_path / "run"
    args = ["--config", str(tmp_path / "c.toml"), "--target", str(target)]
    assert main(["run", "--out", str(out), *args, "--quiet"]) == 0
    assert len(read_passes(out)) == 4 and Ledger(out).count() == 4
    assert read_truth(out).events == _target(DEAD_KNEE, STUCK_FOOT).events
    program = tmp_path / "program"
    command = f"{sys.executable} -m eea target --target {target} --config {tmp_path / 'c.toml'}"
    assert main(["run", "--out", str(program), "--config", str(tmp_path / "c.toml"),
                 "--target-cmd", command, "--quiet"]) == 0  # fmt: skip
    for k in range(1, 5):  # across a process boundary, trial k is trial k
        np.testing.assert_array_equal(
            Ledger(program).read(k)[0].sensors, Ledger(out).read(k)[0].sensors
        )
    half = tmp_path / "cut"  # killed after trial 2 was written: the knee dies on resuming
    killed_run("written:2", "--out", str(half), *args)
    assert main(["resume", str(half), "--quiet"]) == 0
    assert (half / "passes.csv").read_bytes() == (out / "passes.csv").read_bytes()


def read_truth_like(path):
    from eea.config.toml_io import read_toml

    return parse_target(read_toml(path, "target"), str(path))


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ({**DEAD_KNEE, "after_trial": 0}, r"after_trial must be a whole number >= 1"),
        (
            {**DEAD_KNEE, "actuator": "knee_middle"},
            r"actuator 'knee_middle' is not in the robot's model",
        ),
        ({**DEAD_KNEE, "value": -1.0}, r"value must be a number in \[0, 1000\], got -1.0"),
        ({**STUCK_FOOT, "sensor": "T9"}, r"sensor 'T9' is not read by the network"),
        ({**STUCK_FOOT, "value": 0.5}, r"touch sensor 'T2' sticks at 0 or 1, got 0.5"),
        ({**STUCK_FOOT, "joint": "x"}, r"unknown key 'joint'; allowed: after_trial, kind, sensor"),
    ],
)
def test_bad_events_are_refused_in_one_line_before_anything_is_written(
    tmp_path, capsys, event, message
):
    import re

    (tmp_path / "t.toml").write_text(json_to_toml(event))
    (tmp_path / "c.toml").write_text(CONFIG)
    args = ["--config", str(tmp_path / "c.toml"), "--target", str(tmp_path / "t.toml")]
    assert main(["run", "--out", str(tmp_path / "r"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and re.search(message, err), err
    assert not (tmp_path / "r").exists()


def json_to_toml(event: dict) -> str:
    lines = "".join(f"{k} = {json.dumps(v)}\n" for k, v in event.items())
    return (
        "[target]\n"
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in MASSES.items())
        + "[[target.events]]\n"
        + lines
    )
