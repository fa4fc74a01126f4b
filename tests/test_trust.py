"""``[exploration] trust_misfit``: the estimate alone once it fits every trial exactly."""

from __future__ import annotations

import json
import math

import numpy as np

from eea.cli import main
from eea.cycle.exploration import explore_pass
from eea.cycle.metrics import miss
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.rollout import make_engine
from eea.runs.checkpoint import resume_state
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec
from tests.helpers import after_one_trial, refused_config, resumes_bit_for_bit, tiny_run

ENSEMBLE = {"ensemble": 3, "ensemble_source": "uncertainty"}


def _default_genome(robot, tiny_config) -> np.ndarray:
    """(genes,) the default simulator's genome: no mass added, no lag."""
    space = Problem.build(tiny_config(), robot).space
    return space.encode(np.zeros(space.n_genes))[0]


def _from(robot, tiny_config, spec: TargetSpec, estimate: np.ndarray | None, **exploration):
    """Passes 2 and 3 after one trial, the estimation seeded with ``estimate``."""
    cfg = tiny_config(run={"passes": 3}, exploration={**ENSEMBLE, **exploration})
    problem, engine = Problem.build(cfg, robot), make_engine("auto", 1)
    return problem, after_one_trial(problem, engine, SimulatedTarget(robot, spec, engine), estimate)


def test_an_estimate_that_fits_every_trial_exactly_is_explored_alone(robot, tiny_config):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))  # the default itself
    truth = _default_genome(robot, tiny_config)
    problem, cycle = _from(robot, tiny_config, same, truth)
    for record, state in cycle:  # the estimation keeps the truth it was seeded with
        np.testing.assert_array_equal(record.estimation.genome, truth)
        assert state.last_fitness == record.estimation.fitness == 1.0
    assert [r.trusted for r, _ in cycle] == [False, True]  # pass 2 after a seed, not a fit
    (_, after_second), (trusted, _) = cycle
    assert trusted.predicted_sd == 0 and trusted.predicted_distance == trusted.sim_distance
    assert trusted.exploration.rollouts == trusted.exploration.evaluations  # one simulator
    plain = explore_pass(  # what plain exploration from that state gives
        problem,
        make_engine("auto", 1),
        3,
        after_second.best_estimate,
        after_second.top_estimates,
        after_second.spreads,
        plain=True,
    )
    np.testing.assert_array_equal(trusted.controller, plain.controller)


def test_an_estimate_that_fits_nearly_is_not_trusted_and_the_bound_decides(robot, tiny_config):
    heavier = TargetSpec("t", robot.default_masses + 0.05, np.zeros(8, dtype=int))
    truth = _default_genome(robot, tiny_config)  # 0.05 kg off
    problem, cycle = _from(robot, tiny_config, heavier, truth)
    (second, after_second), (third, _) = cycle
    misfit = 1 - after_second.last_fitness
    assert 1e-8 < misfit < 0.05  # close, not exact
    assert not second.trusted and not third.trusted
    assert third.exploration.rollouts == 3 * third.exploration.evaluations  # the ensemble
    _, loose = _from(robot, tiny_config, heavier, truth, trust_misfit=0.05)
    assert [r.trusted for r, _ in loose] == [False, True]
    # the misfit is 1 - the estimation fitness of the estimate over every recording
    engine = make_engine("auto", 1)
    evaluate = estimation_fitness(problem, engine, list(after_second.recordings))
    fitness, _ = evaluate(second.estimation.genome[None])
    assert math.isclose(1 - fitness[0], misfit, rel_tol=1e-9)


def test_a_zero_bound_never_trusts_even_an_exact_fit(robot, tiny_config):
    same = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))
    truth = _default_genome(robot, tiny_config)
    _, cycle = _from(robot, tiny_config, same, truth, trust_misfit=0.0)
    assert cycle[0][1].last_fitness == 1.0  # misfit 0, and still not trusted
    assert not any(r.trusted for r, _ in cycle)


def test_miss_is_the_share_of_the_prediction():
    assert miss(2.2, 2.0) == abs(2.2 - 2.0) / 2.0
    assert miss(-1.0, -2.0) == 0.5
    assert miss(0.0, 0.0) == 0.0 and miss(1.0, 0.0) == math.inf  # 0 m predicted, 0 m walked
    assert miss(3.0, 3.0) == 0.0


CONFIG = (
    "[run]\npasses = 3\nseed = 6\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    'steps = 60\nensemble = 3\nensemble_source = "uncertainty"\n'
    "trust_misfit = 0.5\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


def test_a_run_that_trusts_resumes_bit_for_bit(tmp_path):
    out = tiny_run(tmp_path, CONFIG)
    rows = read_passes(out)
    fits = [r["estimation_fitness"] for r in rows]
    assert [r["predicted_sd"] == 0 for r in rows] == [False, 1 - fits[0] <= 0.5, 1 - fits[1] <= 0.5]
    assert rows[-1]["predicted_sd"] == 0
    doc = json.loads((out / "checkpoint.json").read_text())
    assert resume_state(out, doc).last_fitness == fits[-1]
    resumes_bit_for_bit(tmp_path, CONFIG, out)


def test_the_pass_line_says_which_passes_trusted_the_estimate(tmp_path, capsys):
    (tmp_path / "c.toml").write_text(CONFIG)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(tmp_path / "c.toml")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.lstrip().startswith("pass ")]
    flagged = ["the estimate alone: trusted" in ln for ln in lines if "/3  sim" in ln]
    assert flagged == [r["predicted_sd"] == 0 for r in read_passes(out)] == [False, True, True]


def test_a_misfit_bound_out_of_range_is_refused_in_one_line(tmp_path, capsys):
    err = refused_config(tmp_path, capsys, "[exploration]\ntrust_misfit = 2.0\n")
    assert "trust_misfit" in err and "[0, 1]" in err
