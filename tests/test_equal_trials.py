"""Baselines at equal target trials: best of N, the oracle, and the report's verdicts."""

from __future__ import annotations

import json

import numpy as np

from eea.config import from_dict
from eea.cycle.problem import Problem
from eea.outputs import equal_trials
from eea.runs.targets import SimulatedTarget, load_target
from eea.study.baselines import (
    best_so_far,
    domain_randomisation,
    noise_injection,
    oracle,
    run_baselines,
)
from eea.study.replication import load_replication
from tests.test_report import synthetic_run

TINY = {
    "run": {"passes": 2, "seed": 4, "threads": 1},
    "exploration": {"population": 8, "generations": 2, "steps": 60},
    "estimation": {"population": 8, "generations": 2},
    "baselines": {"no_estimation_trials": 1, "target_generations": 2, "noise_simulators": 2,
                  "best_of": 3},
}  # fmt: skip


def test_best_so_far_is_the_running_maximum():
    got = best_so_far([1.0, 0.5, 2.0], 5)
    np.testing.assert_array_equal(got[:3], [1.0, 1.0, 2.0])
    assert np.isnan(got[3:]).all()
    np.testing.assert_array_equal(best_so_far([3.0, 4.0, 1.0], 2), [3.0, 4.0])


def test_domain_randomisation_starts_with_noise_injection_and_the_oracle_is_exact(engine):
    problem = Problem.build(from_dict(TINY))
    spec = load_target("paper")
    target = lambda: SimulatedTarget(problem.robot, spec, engine)  # noqa: E731
    first = noise_injection(problem, engine, target())
    dr = domain_randomisation(problem, engine, target())  # computes controller 0 itself
    assert dr["trials"] == 3 and dr["target_distances"][0] == first["target_distance"]
    assert dr["sim_distances"][0] == first["sim_distance"]
    assert len(set(dr["target_distances"])) == 3  # three controllers, three draws
    assert domain_randomisation(problem, engine, target(), first) == dr  # reusing it
    found = oracle(problem, engine, spec.simulator(problem.robot), target())
    # explored in the hidden truth itself: each controller walks on the target exactly
    # what it walked in its simulator
    np.testing.assert_allclose(found["target_distances"], found["sim_distances"], atol=1e-9)


def test_baselines_of_an_earlier_eea_are_kept_and_only_the_new_ones_run(engine):
    problem = Problem.build(from_dict(TINY))
    spec = load_target("paper")
    old = {"no_estimation": {"x": 1}, "target_evolution": {"x": 2}, "random_prior": {"x": 3}}
    old["noise_injection"] = {"sim_distance": 0.5, "target_distance": 0.25, "trials": 1}
    new = run_baselines(
        problem, engine, lambda: SimulatedTarget(problem.robot, spec, engine), 0.0, done=old
    )
    assert {k: new[k] for k in old} == old  # untouched
    assert new["domain_randomisation"]["target_distances"][0] == 0.25  # the old one reused
    assert "oracle" not in new  # no truth given: a real robot has no oracle


def test_the_report_says_when_the_eea_is_ahead(tmp_path):
    rng = np.random.default_rng(2)
    for r in range(6):
        d = tmp_path / f"run_{r:03d}"
        synthetic_run(d, [5.0, 5.0, 5.0], [1.0, 4.0, 5.0], lag_error=0, mass_error=0.0)
        text = (d / "passes.csv").read_text().splitlines()
        head = text[0].split(",")
        col = head.index("best_target_distance")
        rows = []
        for k, line in enumerate(text[1:]):
            cells = line.split(",")
            cells[col] = repr([1.0, 4.0, 5.0][k] + 0.1 * rng.normal())
            rows.append(",".join(cells))
        (d / "passes.csv").write_text("\n".join([text[0], *rows]) + "\n")
        far = [float(x) for x in 3.9 + 0.1 * rng.normal(size=3)]  # DR's best of 3 stays at 3.9
        near = [float(x) for x in 0.5 + 0.1 * rng.normal(size=3)]
        (d / "baselines.json").write_text(
            json.dumps(
                {
                    "domain_randomisation": {"trials": 3, "target_distances": far},
                    "no_estimation": {"trials": 3, "target_distances": near},
                }
            )
        )
    rep = load_replication(tmp_path)
    lines = equal_trials.curves(rep)
    assert set(lines) == {"EEA", "domain_randomisation", "no_estimation"}  # no oracle here
    text = "\n".join(equal_trials.section(rep, tmp_path))
    rows = [r for r in text.splitlines() if r.startswith("| ") and r[2].isdigit()]
    assert len(rows) == 3
    assert "behind" in rows[0].split("|")[3] and "yes" in rows[0].split("|")[4]  # 1 trial
    assert "yes" in rows[2].split("|")[3]  # 3 trials: 5.0 against 3.9 or so
    assert (tmp_path / "equal_trials.png").stat().st_size > 1000
