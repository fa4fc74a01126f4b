"""Finding what is missing (``[estimation] find_missing``): an undeclared difference added."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from eea.config import from_dict
from eea.cycle.additions import (
    GAIN,
    augmented,
    find_missing,
    held_out_gain,
    library,
    parse,
    text,
)
from eea.cycle.algorithm import run_cycle
from eea.cycle.problem import Problem
from eea.outputs.export import export_pass
from eea.robot.reality import Change
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, parse_target
from tests.helpers import parameters_toml, refused_config, resumes_bit_for_bit, target_run

MASSES = [
    {"kind": "body_mass", "body": "torso", "range": [0.0, 3.0]},
    {"kind": "body_mass", "body": "lower_back", "range": [0.0, 3.0]},
]
TRUTH = [
    {"kind": "body_mass", "body": "torso", "value": 1.2},
    {"kind": "body_mass", "body": "lower_back", "value": 0.0},
]
WEAK_SERVOS = [{"kind": "servo_kp", "actuator": "*", "value": 56.0}]  # 0.7 of the model's 80
ESTIMATION = {
    "header": 40,
    "population": 40,
    "generations": 12,
    "misfit_check": "restarts",
    "find_missing": "library",
    "parameters": MASSES,
}


def _problem(passes: int = 3) -> Problem:
    raw = {
        "run": {"passes": passes, "seed": 3, "threads": 1},
        "exploration": {"population": 8, "generations": 2, "steps": 100},
        "estimation": ESTIMATION,
    }
    return Problem.build(from_dict(raw))


def _target(problem: Problem, model: list | None) -> SimulatedTarget:
    table = {"parameters": TRUTH, **({"model": model} if model else {})}
    spec = parse_target({"target": table}, "t")
    return SimulatedTarget(problem.robot, spec, make_engine("auto", 1))


def _trials(problem, target, n=2):
    rng = np.random.default_rng(1)
    weights = problem.robot.shape.weights
    return [target.trial(rng.uniform(-1, 1, weights), 100) for _ in range(n)]


def test_weaker_servos_are_found_named_and_valued_from_two_trials():
    problem, engine = _problem(), make_engine("auto", 1)
    trials = _trials(problem, _target(problem, WEAK_SERVOS))
    truth = problem.space.encode(np.array([[1.2, 0.0]]))[0]
    ((added),) = find_missing(problem, engine, truth, trials, ())
    assert (added.kind, added.name) == ("servo_kp", "*")
    assert added.value[0] == pytest.approx(56.0, abs=0.7)  # 1% of the range searched
    # with it the model reproduces the trials: nothing else pays for itself
    again = find_missing(problem, engine, truth, trials, (added,))
    assert len(again) == 1 and again[0].value[0] == pytest.approx(56.0, abs=0.7)


def test_nothing_is_added_to_a_model_that_explains_the_trials_or_from_one_trial():
    problem, engine = _problem(), make_engine("auto", 1)
    truth = problem.space.encode(np.array([[1.2, 0.0]]))[0]
    assert find_missing(problem, engine, truth, _trials(problem, _target(problem, None)), ()) == ()
    one = _trials(problem, _target(problem, WEAK_SERVOS), n=1)  # nothing to hold out
    assert find_missing(problem, engine, truth, one, ()) == ()


def test_an_addition_pays_for_itself_only_on_trials_left_out_of_its_fit():
    base = np.array([0.9, 0.9, 0.9])
    # each value fits one trial alone perfectly and the others worse: no held-out gain
    overfit = np.array([[1.0, 0.8, 0.8], [0.8, 1.0, 0.8], [0.8, 0.8, 1.0]])
    assert held_out_gain(overfit, base) < 0
    # one value fits every trial better: its gain is what it brings to each
    general = np.array([[0.95, 0.96, 0.97], [0.9, 0.9, 0.9]])
    assert held_out_gain(general, base) == pytest.approx(0.06) and 0.06 > GAIN


def test_the_library_covers_every_servo_joint_and_the_contacts_and_round_trips():
    problem = _problem()
    names = {(k, n) for k, n, _ in library(problem.robot)}
    assert {("servo_kp", "*"), ("servo_kp", "knee_back"), ("joint_armature", "*")} <= names
    assert ("geom_solref", "*") in names and ("joint_armature", "knee_back") not in names
    kp = next(v for k, n, v in library(problem.robot) if (k, n) == ("servo_kp", "*"))
    assert kp.min() == pytest.approx(40.0) and kp.max() == pytest.approx(96.0)
    added = (Change("servo_kp", "*", (56.078125,)), Change("geom_solref", "*", (0.035, 1.0)))
    assert parse(text(added)) == added and parse("") == ()
    stiffer = augmented(problem, added[:1]).robot.model
    np.testing.assert_allclose(stiffer.actuator_gainprm[:, 0], 56.078125, rtol=1e-5)
    assert (problem.robot.model.actuator_gainprm[:, 0] == 80.0).all()


def test_the_cycle_adds_what_is_missing_and_then_fits_the_declared_truth():
    """Added after trial 2; by trial 4 the estimate, the addition refined with the declared
    unknowns (a gene), reproduces every trial and is the truth (the kp to 0.2% of the
    library's range, the masses to 0.02 kg)."""
    problem, engine = _problem(passes=4), make_engine("auto", 1)
    records = [r for r, _ in run_cycle(problem, engine, _target(problem, WEAK_SERVOS))]
    assert records[0].estimate_status == "misfit" and records[0].added == ()  # one trial
    (added,) = records[1].added
    assert (added.kind, added.name) == ("servo_kp", "*")
    last = records[-1]
    assert last.estimate_status == "ok" and last.estimation.fitness > 0.999
    (again,) = last.added
    assert (again.kind, again.name) == ("servo_kp", "*") and abs(again.value[0] - 56.0) < 0.1
    np.testing.assert_allclose(last.parameters, [1.2, 0.0], atol=0.02)


CONFIG = (
    "[run]\npasses = 3\nseed = 3\nthreads = 1\n"
    "[exploration]\npopulation = 8\ngenerations = 2\nsteps = 100\n"
    "[estimation]\nheader = 40\npopulation = 40\ngenerations = 12\n"
    'misfit_check = "restarts"\nfind_missing = "library"\n' + parameters_toml(MASSES)
)


def test_a_run_records_exports_and_resumes_its_additions_bit_for_bit(tmp_path):
    out, args = target_run(tmp_path, CONFIG, {"parameters": TRUTH, "model": WEAK_SERVOS})
    rows = read_passes(out)
    (added,) = parse(rows[2]["added"])  # refined in pass 3: the exported value
    assert rows[0]["added"] == "" and (added.kind, added.name) == ("servo_kp", "*")
    assert added.value[0] == pytest.approx(56.0, abs=0.7)
    document, p = export_pass(out)
    assert p == 3 and f"found missing: {text((added,))}" in document
    exported = mujoco.MjModel.from_xml_string(document)
    assert exported.actuator_gainprm[:, 0] == pytest.approx(56.0, abs=0.7)
    resumes_bit_for_bit(tmp_path, CONFIG, out, cuts=("written:2",), args=args)  # with it


def test_find_missing_without_the_check_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, '[estimation]\nfind_missing = "library"\n')
    assert "find_missing needs misfit_check" in err
