"""The change check (``[trial] change_check = "retest"``): a target that breaks is noticed."""

from __future__ import annotations

import csv
import math
from dataclasses import replace

import numpy as np

from eea.cli import main
from eea.config import Config, load_config
from eea.cycle import algorithm
from eea.cycle.change import (
    CHANGE_MARGIN,
    RECOVERY_TRIALS,
    change_score,
    detected,
    fitted,
    recovering,
    recovery_seeds,
)
from eea.cycle.diagnosis import diagnose
from eea.cycle.exploration import explore
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.cycle.state import CycleState
from eea.cycle.stuck import stuck_candidates, with_stuck
from eea.cycle.trial import Recording
from eea.outputs.changes import changes_section
from eea.outputs.summary import run_summary
from eea.robot.simparams import SimParams
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.store import CHANGE_COLUMNS, load_pass, read_passes
from eea.runs.targets import parse_target
from eea.runs.writer import pass_simulator
from tests.helpers import DAMAGE_MASSES, damaged_trials, killed_run, refused_config

MASSES = DAMAGE_MASSES
CONFIG = (
    "[run]\npasses = 5\nseed = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 60\nensemble = 1\n[estimation]\npopulation = 8\ngenerations = 2\n"
)
CHECKED = CONFIG + '[trial]\nchange_check = "retest"\n'
DEAD_KNEE = {"after_trial": 3, "kind": "actuator_gain", "actuator": "knee_back", "value": 0.0}


def _run(tmp_path, name, config, events=(), noise=None):
    table = {**MASSES, "events": list(events)}
    spec = parse_target({"target": table if noise is None else {**table, "noise": noise}}, name)
    (tmp_path / f"{name}.toml").write_text(spec.to_toml())
    (tmp_path / f"{name}_c.toml").write_text(config)
    out = tmp_path / name
    args = [
        "--config",
        str(tmp_path / f"{name}_c.toml"),
        "--target",
        str(tmp_path / f"{name}.toml"),
    ]
    assert main(["run", "--out", str(out), *args, "--quiet"]) == 0
    return out, args


def _rows(out):
    return list(csv.DictReader(open(out / "passes.csv", newline="")))


def _recording(sensors, fell=-1):
    return Recording(np.zeros(3), np.asarray(sensors, float), None, fell=fell)


def test_the_score_is_zero_for_a_repeat_and_the_first_retest_only_measures_the_noise():
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (50, 4))
    assert change_score(_recording(a), _recording(a.copy())) == 0.0
    b = a + 0.1
    assert math.isclose(change_score(_recording(a), _recording(b)), 0.1, rel_tol=1e-9)
    assert change_score(_recording(a), _recording(a[:30], fell=29)) >= 1.0  # it fell now
    assert not detected(0.5, math.nan)  # nothing yet says how noisy the target is
    assert detected(1e-6, 0.0) and not detected(0.0, 0.0)  # a deterministic target
    assert not detected(CHANGE_MARGIN * 0.2, 0.2) and detected(CHANGE_MARGIN * 0.2 + 1e-6, 0.2)
    r = [_recording(a) for _ in range(5)]
    assert fitted(tuple(r), 2, frozenset({3})) == [r[1], r[3], r[4]]


def test_an_unchanged_deterministic_target_runs_exactly_as_without_the_check(tmp_path):
    plain, _ = _run(tmp_path, "plain", CONFIG)
    checked, _ = _run(tmp_path, "checked", CHECKED)
    new = {"target_trials", *CHANGE_COLUMNS}
    for p, (a, b) in enumerate(zip(_rows(plain), _rows(checked), strict=True), start=1):
        assert {k: v for k, v in b.items() if k not in new} == {
            k: v for k, v in a.items() if k != "target_trials"
        }
        assert int(b["target_trials"]) == 2 * p - 1  # one retest per pass from pass 2
        assert b["change_detected"] == "0" and b["change_since"] == "1"
        assert b["change_diagnosis"] == ""  # no change, nothing broke
        assert (p == 1 and b["change_score"] == "nan") or float(b["change_score"]) == 0.0
    assert "change_score" not in _rows(plain)[0]  # no check, no columns
    assert changes_section([plain]) == [] and "## Changes of the target" in changes_section(
        [checked]
    )  # the report says a checked run found none


def test_a_dead_knee_is_found_in_the_pass_of_its_first_trial_and_the_trials_before_forgotten(
    tmp_path,
):
    out, _ = _run(tmp_path, "dead", CHECKED, [DEAD_KNEE])
    rows = read_passes(out)
    assert [int(r["change_detected"]) for r in rows] == [0, 0, 1, 0, 0]
    third = rows[2]  # trials 4 (its controller, the first with the dead knee) and 5 (retest)
    since = int(third["change_since"])
    assert 2 <= since <= 4 and int(rows[-1]["change_since"]) == since
    assert third["change_score"] > 0  # then it recovers: no retest (`test_recovery_...`)
    assert all(math.isnan(r["change_score"]) for r in rows[3:])
    ledger = Ledger(out)
    trials = tuple(ledger.read(i)[0] for i in range(1, ledger.count() + 1))
    skipped = frozenset(int(r["target_trials"]) for r in rows[1:] if not r["change_detected"])
    kept = fitted(trials[:5], since, skipped)
    assert len(kept) == 5 - since + 1 - sum(s < 5 and s >= since for s in skipped)
    problem = Problem.build(load_config(tmp_path / "dead_c.toml"))
    fit = estimation_fitness(problem, make_engine("auto", 1), kept)
    genome = np.asarray(load_pass(out, 3)["estimate"])[None]
    assert float(np.asarray(fit(genome)[0]).ravel()[0]) == third["estimation_fitness"]
    after = [t.walked for t in trials[since - 1 : 5] if math.isfinite(t.walked)]
    assert third["best_target_distance"] in after  # the champion is one of the trials after it
    assert third["best_target_distance"] == max(
        trials[3].walked if math.isfinite(trials[3].walked) else -math.inf, trials[4].walked
    )
    said = [line for line in run_summary(out) if line.startswith("the target changed")]
    assert len(said) == 1 and "found in pass 3 " in said[0] and "what broke: " in said[0]
    assert f"- `dead`: {said[0]}" in changes_section([out])


def test_recovery_tries_new_controllers_on_the_changed_robot_then_watches_again(tmp_path):
    config = CHECKED.replace("passes = 5", f"passes = {4 + RECOVERY_TRIALS}")
    out, _ = _run(tmp_path, "recover", config, [DEAD_KNEE])
    rows = read_passes(out)
    found = [int(r["change_detected"]) for r in rows].index(1)
    at = int(rows[found]["target_trials"])  # the retest that found it
    quiet = rows[found + 1 : found + 1 + RECOVERY_TRIALS]
    assert int(rows[found]["champion_trial"]) >= at  # known to be on the changed robot
    assert [int(r["target_trials"]) for r in quiet] == [at + k + 1 for k in range(RECOVERY_TRIALS)]
    assert all(math.isnan(r["change_score"]) for r in quiet)  # one new controller a trial
    watch = rows[found + 1 + RECOVERY_TRIALS]  # then the champion is retried again
    assert int(watch["target_trials"]) == at + RECOVERY_TRIALS + 2
    assert watch["change_score"] == 0.0 and watch["change_detected"] == 0
    since = int(rows[-1]["change_since"])
    assert all(int(r["champion_trial"]) >= since for r in rows[found:])
    # a champion whose latest trial may be from before the change is retried at once
    state = CycleState(recordings=(_recording(np.zeros((9, 2))),) * at, change_at=at, found_at=at)
    assert recovering(replace(state, champion_trial=at))
    assert not recovering(replace(state, champion_trial=at - 1))  # the pass's own trial
    assert not recovering(replace(state, champion_trial=0))  # none: every trial fell
    assert not recovering(replace(state, change_at=0, found_at=0))  # no change yet
    # the same change found again 2 trials later (a champion of unknown side retried):
    # recovery counts from that retest, RECOVERY_TRIALS after the first one
    again = replace(state, champion_trial=at + 1, found_at=at + 2)
    assert recovering(replace(again, recordings=state.recordings[:1] * (at + RECOVERY_TRIALS)))
    late = replace(state, champion_trial=at, recordings=state.recordings * 2)
    assert not recovering(late)  # RECOVERY_TRIALS later: watching for a further change


def test_a_run_with_the_check_resumes_bit_for_bit_across_the_change(tmp_path):
    out, args = _run(tmp_path, "whole", CHECKED, [DEAD_KNEE])
    assert read_passes(out)[3]["change_diagnosis"]  # what broke, said after the change
    for cut in ("estimation:4:1", "exploration:5:1"):  # after the change, mid-pass
        half = tmp_path / cut.replace(":", "_")
        killed_run(cut, "--out", str(half), *args)
        assert main(["resume", str(half), "--quiet"]) == 0
        assert (half / "passes.csv").read_bytes() == (out / "passes.csv").read_bytes()


def test_a_dead_motor_is_named_from_two_trials_after_it():
    dead = {"kind": "actuator_gain", "actuator": "knee_left", "value": 0.0}
    problem, truth, before, after = damaged_trials(dead)
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name, found.value) == ("actuator_gain", "knee_left", 0.0)
    assert found.fitness == 1.0 > found.unchanged  # the damaged truth repeats them exactly
    assert found.low == found.high == 0.0 and "knee_left 0 " in found.text()


def test_a_stuck_foot_sensor_is_named_from_its_readings():
    stuck = {"kind": "sensor_stuck", "sensor": "T3", "value": 1}
    problem, truth, before, after = damaged_trials(stuck)
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name, found.value) == ("sensor_stuck", "T3", 1.0)
    # From then on the cycle estimates and explores in the robot with that foot stuck
    # (with_stuck): there the damaged truth repeats the trials after it exactly, where the
    # intact robot's senses a touch the damaged one never reports.
    engine = make_engine("auto", 1)
    genome = problem.space.encode(truth[None])
    stuck_problem = with_stuck(problem, found)
    assert stuck_problem.robot.stuck == (("T3", 1.0),)
    assert estimation_fitness(stuck_problem, engine, after)(genome)[0][0] == 1.0
    assert estimation_fitness(problem, engine, after)(genome)[0][0] < 0.99
    assert with_stuck(problem, None) is problem


def test_a_reading_held_for_an_innocent_reason_is_not_named_stuck():
    # One trial after the back knee dies, the front foot never touches: its sensor holds 0
    # as a stuck one would. The dead knee reproduces the trial exactly; that foot stuck
    # in the estimate before the change does not, so the knee is named.
    dead = {"kind": "actuator_gain", "actuator": "knee_back", "value": 0.0}
    problem, truth, before, after = damaged_trials(dead, n=1)
    assert stuck_candidates(problem, before, after) == [("T1", 0.0)]
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name, found.value) == ("actuator_gain", "knee_back", 0.0)


def test_a_noisy_unchanged_target_raises_no_change(tmp_path):
    noise = {"seed": 3, "sensor_sd": 0.02, "touch_flip": 0.01, "start_qpos_sd": 0.002}
    out, _ = _run(tmp_path, "noisy", CHECKED, noise=noise)
    rows = read_passes(out)
    assert all(r["change_score"] > 0 for r in rows[1:])  # the noise is seen...
    assert not any(r["change_detected"] for r in rows)  # ...and not taken for a change


def test_a_bad_change_check_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, '[trial]\nchange_check = "sometimes"\n')
    assert "change_check" in err and "off, retest" in err


def test_a_change_no_unknown_expresses_is_explored_in_and_one_they_express_is_left_to_them():
    from eea.cycle.diagnosis import damaged_exploration
    from eea.cycle.fault import Diagnosis
    from eea.cycle.state import CycleState

    problem = Problem.build(Config())
    truth = parse_target({"target": MASSES}, "t").truth(problem.robot, problem.space)
    state = CycleState(before_change=truth, spreads=np.full(len(truth), 0.1))
    dead = Diagnosis("actuator_gain", "knee_left", 0.0, 0.0, 0.05, 0.99, 0.9)
    wide, genome, top, spreads = damaged_exploration(problem, dead, state)
    values = wide.space.decode(genome[None])[0]
    n = len(truth)
    np.testing.assert_allclose(values[:n], truth, atol=1e-12)  # the robot before the change
    gains = {p.name: v for p, v in zip(wide.space.parameters[n:], values[n:], strict=True)}
    assert gains.pop("knee_left") == 0.0 and set(gains.values()) == {1.0}  # one motor dead
    sim = wide.space.simulators(genome[None])
    column = next(i for i, f in enumerate(sim.fields) if f.name == "knee_left")
    assert sim.values[0, column] == 0.0 and top.shape == (1, len(genome))
    assert (spreads[:n] == 0.1).all() and (spreads[n:] == 0).all()
    heavier = Diagnosis("body_mass", "torso", 1.0, 0.9, 1.1, 0.99, 0.9)  # a declared unknown
    stuck = Diagnosis("sensor_stuck", "T2", 1.0, 1.0, 1.0)
    assert damaged_exploration(problem, heavier, state) is None
    assert damaged_exploration(problem, stuck, state) is None
    assert damaged_exploration(problem, None, state) is None


def test_a_declared_unknown_is_diagnosed_past_its_range_and_explored_in_beyond_it():
    from eea.config import from_dict
    from eea.cycle.diagnosis import FRICTION_RANGE, damaged_exploration, library
    from eea.cycle.fault import Diagnosis

    floor = {"kind": "geom_friction", "geom": "*", "range": [0.4, 1.2]}  # the Go1's own
    config = from_dict({"estimation": {"parameters": [floor]}})
    icy = {"kind": "geom_friction", "geom": "*", "value": 0.3}  # below the declared range
    model = {"parameters": [{"kind": "geom_friction", "geom": "*", "value": 1.0}]}
    problem, truth, before, after = damaged_trials(icy, config=config, truth=model)
    (swept,) = [p for p in library(problem) if p.kind == "geom_friction"]
    assert (swept.low, swept.high) == FRICTION_RANGE  # a change lies outside the prior
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name) == ("geom_friction", "*")
    assert abs(found.value - 0.3) < 0.01 and found.fitness > found.unchanged
    state = CycleState(before_change=truth, spreads=np.full(1, 0.1))
    wide, genome, _, spreads = damaged_exploration(problem, found, state)
    sim = wide.space.simulators(genome[None])
    assert sim.values[0, 0] == found.value and spreads[0] == 0.0  # explored at 0.3
    inside = Diagnosis("geom_friction", "*", 0.5, 0.5, 0.5, 0.99, 0.9)
    assert damaged_exploration(problem, inside, state) is None  # the estimation's to fit


def test_after_a_change_each_exploration_starts_from_the_champion(tmp_path, monkeypatch):
    seeded: dict[int, np.ndarray | None] = {}
    real = algorithm.explore_pass

    def spy(*args, seeds=None, **kwargs):
        seeded[args[2]] = seeds  # (problem, engine, p, ...)
        return real(*args, seeds=seeds, **kwargs)

    monkeypatch.setattr(algorithm, "explore_pass", spy)
    out, _ = _run(tmp_path, "seeded", CHECKED.replace("passes = 5", "passes = 6"), [DEAD_KNEE])
    rows = read_passes(out)
    found = [int(r["change_detected"]) for r in rows].index(1) + 1  # the pass that found it
    assert sorted(seeded) == list(range(1, 7))
    assert all(seeded[p] is None for p in range(1, found + 1))  # random, as the paper's
    problem = Problem.build(load_config(tmp_path / "seeded_c.toml"))
    engine, robot = make_engine("auto", 1), problem.robot
    steps = problem.config.exploration.steps
    for p in range(found + 1, len(rows) + 1):  # the champion before the pass, alone
        champ = load_pass(out, int(rows[p - 2]["best_pass"]))["controller"]
        assert seeded[p].shape == (1, robot.shape.weights) and (seeded[p][0] == champ).all()
        arrays = load_pass(out, p)
        assert "simulator_fields" in arrays  # explored in the diagnosed robot: a dead knee
        there = engine.rollout(robot, pass_simulator(arrays, problem.space), champ[None], steps)
        walks = float(forward_distance(there.com[0], robot.forward))
        assert int(there.fell[0]) >= 0 or rows[p - 1]["sim_distance"] >= walks  # kept or beaten
    assert recovery_seeds(CycleState(), seeded=True) is None  # no champion: nothing to seed


def test_start_champion_seeds_every_exploration_after_the_first_and_random_seeds_none(
    tmp_path, monkeypatch
):
    seeded: dict[str, dict[int, np.ndarray | None]] = {"random": {}, "champion": {}}
    real = algorithm.explore_pass
    start = ["random"]

    def spy(*args, seeds=None, **kwargs):
        seeded[start[0]][args[2]] = seeds  # (problem, engine, p, ...)
        return real(*args, seeds=seeds, **kwargs)

    monkeypatch.setattr(algorithm, "explore_pass", spy)
    _run(tmp_path, "random", CONFIG)
    start[0] = "champion"
    config = CONFIG.replace("[exploration]\n", '[exploration]\nstart = "champion"\n')
    out, _ = _run(tmp_path, "champion", config)
    assert sorted(seeded["random"]) == sorted(seeded["champion"]) == list(range(1, 6))
    assert all(s is None for s in seeded["random"].values())  # the paper's: random genomes
    assert seeded["champion"][1] is None  # no trial yet: no champion
    rows = read_passes(out)
    problem = Problem.build(load_config(tmp_path / "champion_c.toml"))
    engine, robot = make_engine("auto", 1), problem.robot
    steps = problem.config.exploration.steps
    for p in range(2, len(rows) + 1):  # the champion before the pass, kept unless beaten
        champ = load_pass(out, int(rows[p - 2]["best_pass"]))["controller"]
        assert (seeded["champion"][p][0] == champ).all()
        there = engine.rollout(robot, pass_simulator(load_pass(out, p), problem.space),
                               champ[None], steps)  # fmt: skip
        walks = float(forward_distance(there.com[0], robot.forward))
        assert int(there.fell[0]) >= 0 or rows[p - 1]["sim_distance"] >= walks - 1e-9


def test_an_exploration_seeded_with_a_walking_controller_keeps_it_unless_it_finds_better(
    robot, engine, tiny_config
):
    config = tiny_config(exploration={"population": 24, "generations": 6, "steps": 100})
    problem = Problem.build(config, robot)
    sim = SimParams.default(robot)
    walker = explore(problem, engine, sim, np.random.default_rng(3))  # 24 + 5 x 12 evaluations
    small = Problem.build(
        tiny_config(exploration={"population": 6, "generations": 1, "steps": 100}), robot
    )
    fresh = explore(small, engine, sim, np.random.default_rng(4))
    kept = explore(small, engine, sim, np.random.default_rng(4), seeds=walker.population[:1])
    assert fresh.fitness < walker.fitness  # six random controllers walk less than it
    assert kept.fitness == walker.fitness and (kept.population[0] == walker.population[0]).all()
