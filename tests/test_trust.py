"""``[exploration] trust_tolerance``: the estimate alone once it predicted a trial's walk."""

from __future__ import annotations

import math

import numpy as np

from eea.cli import main
from eea.cycle.algorithm import miss, run_cycle
from eea.cycle.exploration import explore_pass
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec
from tests.helpers import refused_config, resumes_bit_for_bit, tiny_run

ENSEMBLE = {"ensemble": 3, "ensemble_source": "uncertainty", "trust_check": "last"}


def _cycle(robot, tiny_config, trust: float, spec: TargetSpec, passes: int = 3):
    cfg = tiny_config(run={"passes": passes}, exploration={**ENSEMBLE, "trust_tolerance": trust})
    engine = make_engine("auto", 1)
    problem = Problem.build(cfg, robot)
    return problem, engine, list(run_cycle(problem, engine, SimulatedTarget(robot, spec, engine)))


def test_a_trial_the_simulator_predicted_makes_the_next_pass_explore_in_the_estimate_alone(
    robot, tiny_config
):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))  # the default itself
    problem, engine, cycle = _cycle(robot, tiny_config, 1e-9, same)
    (first, after_first), (second, after_second), (third, _) = cycle
    assert first.predicted_sd > 0  # pass 1: the ensemble (the prior)
    assert [r.trusted for r, _ in cycle] == [False, True, False]
    assert first.target_distance == first.sim_distance  # the default predicts its own walk
    assert after_first.last_gap == 0.0
    # pass 2 explores in the estimate alone: what plain exploration from that state gives
    plain = explore_pass(
        problem,
        engine,
        2,
        after_first.best_estimate,
        after_first.top_estimates,
        after_first.spreads,
        plain=True,
    )
    np.testing.assert_array_equal(second.controller, plain.controller)
    assert second.predicted_sd == 0 and second.predicted_distance == second.sim_distance
    assert second.exploration.rollouts == second.exploration.evaluations  # one simulator
    # the estimate after one trial of 2 generations is not the truth: it misses, so the
    # ensemble comes back
    assert after_second.last_gap == miss(second.target_distance, second.sim_distance) > 1e-9
    assert third.predicted_sd > 0
    assert third.exploration.rollouts == 3 * third.exploration.evaluations


def test_off_by_default_and_below_the_miss_it_changes_nothing(robot, tiny_config):
    spec = TargetSpec("t", robot.default_masses + 0.5, np.array([1, 2, 3, 0, 1, 2, 0, 1]))
    _, _, off = _cycle(robot, tiny_config, 0.0, spec)
    _, _, strict = _cycle(robot, tiny_config, 1e-12, spec)
    assert all(r.predicted_sd > 0 for r, _ in off)
    assert min(s.last_gap for _, s in off) > 1e-12
    for (a, _), (b, _) in zip(off, strict):
        np.testing.assert_array_equal(a.controller, b.controller)
        assert a.predicted_distance == b.predicted_distance


def test_miss_is_the_share_of_the_prediction():
    assert miss(2.2, 2.0) == abs(2.2 - 2.0) / 2.0
    assert miss(-1.0, -2.0) == 0.5
    assert miss(0.0, 0.0) == 0.0 and miss(1.0, 0.0) == math.inf  # 0 m predicted, 0 m walked
    assert miss(3.0, 3.0) == 0.0


CONFIG = (
    "[run]\npasses = 3\nseed = 6\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    'steps = 60\nensemble = 3\nensemble_source = "uncertainty"\ntrust_tolerance = 0.5\n'
    'trust_check = "last"\n'
    "[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_a_run_that_trusts_resumes_bit_for_bit(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    rows = read_passes(out)
    gaps = [miss(r["target_distance"], r["sim_distance"]) for r in rows]
    plain = [r["predicted_sd"] == 0 for r in rows]
    assert plain == [False, gaps[0] <= 0.5, gaps[1] <= 0.5] and any(plain)
    resumes_bit_for_bit(tmp_path, CONFIG, out)


def test_a_tolerance_out_of_range_is_refused(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, "[exploration]\ntrust_tolerance = 1.5\n")
    assert "trust_tolerance" in err and "[0, 1]" in err


def test_the_pass_line_says_which_passes_trusted_the_estimate(tmp_path, capsys):
    (tmp_path / "c.toml").write_text(CONFIG)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(tmp_path / "c.toml")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.lstrip().startswith("pass ")]
    flagged = ["the estimate alone: trusted" in ln for ln in lines if "/3  sim" in ln]
    assert flagged == [r["predicted_sd"] == 0 for r in read_passes(out)] == [False, True, True]


def test_a_trusted_pass_with_the_champion_start_goes_on_from_the_champion(robot, tiny_config):
    spec = TargetSpec("t", robot.default_masses + 0.3, np.array([1, 0, 2, 0, 1, 0, 0, 1]))
    exploration = {**ENSEMBLE, "trust_tolerance": 1.0, "trusted_start": "champion"}
    cfg = tiny_config(run={"passes": 4}, exploration=exploration)
    engine = make_engine("auto", 1)
    problem = Problem.build(cfg, robot)
    cycle = list(run_cycle(problem, engine, SimulatedTarget(robot, spec, engine)))
    steps = cfg.exploration.steps
    seeded = 0
    for (record, _), (_, before) in zip(cycle[1:], cycle):
        if not record.trusted:
            continue
        seeded += 1
        # the champion is in the initial population, and the GA keeps its best: the pass's
        # controller walks at least as far as the champion in the simulator explored in
        champ = engine.rollout(robot, record.simulator, before.champion[None], steps)
        walked = float(forward_distance(champ.com[0], robot.forward))
        assert record.sim_distance >= walked - 1e-12
        again = explore_pass(
            problem,
            engine,
            record.index,
            before.best_estimate,
            before.top_estimates,
            before.spreads,
            plain=True,
            seeds=before.champion[None],
        )
        np.testing.assert_array_equal(record.controller, again.controller)
    assert seeded >= 2
    for record, state in cycle:  # the state carries the champion pass's controller
        if state.best_pass == record.index:
            np.testing.assert_array_equal(state.champion, record.controller)


def test_a_run_that_starts_trusted_passes_from_the_champion_resumes_bit_for_bit(tmp_path):
    config = CONFIG.replace(
        "trust_tolerance = 0.5\n", 'trust_tolerance = 0.5\ntrusted_start = "champion"\n'
    )
    out = tiny_run(tmp_path, config)
    default = tiny_run(tmp_path, CONFIG, "default")
    assert [r["predicted_sd"] == 0 for r in read_passes(out)] == [False, True, True]
    rows = (out / "passes.csv").read_text().splitlines()  # header, passes 1-3
    plain = (default / "passes.csv").read_text().splitlines()
    assert rows[:2] == plain[:2] and rows[2] != plain[2]  # pass 2 from pass 1's champion
    resumes_bit_for_bit(tmp_path, config, out, cuts=("written:2",))
