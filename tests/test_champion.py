"""The champion: the controller that walked farthest on the target, kept and exported."""

from __future__ import annotations

import math

import numpy as np

from eea.cli import main
from eea.config import load_config
from eea.cycle.champion import champion
from eea.cycle.metrics import forward_distance
from eea.outputs.controller_file import load_controller
from eea.outputs.export import run_controller
from eea.robot.build import robot_for
from eea.runs.checkpoint import read_checkpoint, resume_state
from eea.runs.store import load_pass, read_passes
from eea.runs.targets import read_truth
from tests.helpers import killed_run, tiny_run

CONFIG = (
    "[run]\npasses = 4\nseed = 5\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 80\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_the_champion_follows_a_hand_made_sequence_of_passes():
    nan = math.nan
    sequence = [nan, 1.5, 0.7, 1.5, 2.25, nan, -3.0, 2.0]  # NaN: a trial without a COM path
    best, best_pass, seen = nan, 0, []
    for p, d in enumerate(sequence, start=1):
        best, best_pass = champion(best, best_pass, d, p)
        seen.append((best_pass, best))
    assert seen[0][0] == 0 and math.isnan(seen[0][1])  # nothing measured yet
    assert [s[0] for s in seen[1:]] == [2, 2, 2, 5, 5, 5, 5]  # a tie keeps the earlier pass
    assert [s[1] for s in seen[4:]] == [2.25] * 4


def test_passes_csv_holds_the_champion_and_resume_keeps_it(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    rows = read_passes(out)
    for i, row in enumerate(rows):
        so_far = [r["target_distance"] for r in rows[: i + 1]]
        assert row["best_target_distance"] == max(so_far)
        assert row["best_pass"] == 1 + int(np.argmax(so_far))
    # the same run killed after pass 2 and resumed carries the champion on
    (tmp_path / "c.toml").write_text(CONFIG)
    half = tmp_path / "half"
    killed_run("written:2", "--out", str(half), "--config", str(tmp_path / "c.toml"))
    assert main(["resume", str(half), "--quiet"]) == 0
    assert (half / "passes.csv").read_bytes() == (out / "passes.csv").read_bytes()
    # the state a resume starts from carries the champion's controller after every pass,
    # where the champion is that last pass and where it is an earlier one
    doc = read_checkpoint(out)
    kinds = set()
    for k, row in enumerate(rows, start=1):
        state = resume_state(out, {**doc, "passes_done": k})
        assert state.best_pass == row["best_pass"]
        assert np.array_equal(state.champion, load_pass(out, state.best_pass)["controller"])
        kinds.add(state.best_pass == k)
    assert kinds == {True, False}


def test_the_exported_champion_walks_its_recorded_distance_in_plain_mujoco(tmp_path, capsys):
    out = tiny_run(tmp_path, CONFIG)
    path = tmp_path / "champion.json"
    assert main(["export", str(out), "--controller", "--out", str(path)]) == 0
    doc = load_controller(path)
    rows = read_passes(out)
    best = max(rows, key=lambda r: r["target_distance"])
    assert doc["pass"] == int(best["pass"]) == int(rows[-1]["best_pass"])
    assert len(doc["inputs"]) == 8 and len(doc["outputs"]) == 8
    assert [b["name"] for b in doc["controller"]["layout"]] == [
        "W_in",
        "w_b1",
        "W_rec",
        "W_out",
        "w_b2",
    ]
    # the hidden target as a plain MuJoCo model, the controller run by a plain Python loop
    robot = robot_for(load_config(out / "config.toml"))
    sim = read_truth(out).simulator(robot)
    model = sim.model(robot)
    com = run_controller(model, doc["controller"]["weights"], sim.lags[0], 80)
    assert forward_distance(com, robot.forward) == best["target_distance"] == doc["target_distance"]
