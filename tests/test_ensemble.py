"""Robust exploration: aggregates, ensembles and their determinism; distance sensitivity."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.algorithm import run_cycle
from eea.cycle.ensemble import aggregate, member_source
from eea.cycle.exploration import explore
from eea.cycle.problem import Problem
from eea.errors import ConfigError
from eea.robot.simparams import SimParams
from eea.rollout import CEngine, NumpyEngine, load_error
from eea.runs.targets import SimulatedTarget, TargetSpec
from eea.search.base import ENSEMBLE, pass_rng
from eea.study.replicate import resolve
from eea.study.sensitivity import distance_spread, perturbation_names


def make(threads: int = 1):
    """The fastest engine available."""
    return NumpyEngine(threads) if load_error() else CEngine(threads)


def test_aggregates_match_hand_values():
    d = np.array([[1.0, 2.0, 3.0, 6.0], [4.0, 4.0, 4.0, 4.0]])
    assert aggregate(d, "mean") == pytest.approx([3.0, 4.0])
    assert aggregate(d, "cvar", fraction=0.5) == pytest.approx([1.5, 4.0])  # worst 2 of 4
    assert aggregate(d, "cvar", fraction=0.25) == pytest.approx([1.0, 4.0])
    assert aggregate(d, "cvar", fraction=0.3) == pytest.approx([1.5, 4.0])  # ceil(1.2) = 2
    assert aggregate(d, "cvar", fraction=1.0) == pytest.approx([3.0, 4.0])
    with pytest.raises(ValueError, match="aggregate must be one of"):
        aggregate(d, "median")


def test_identical_members_aggregate_to_the_member_exactly():
    x = np.array([[0.1, 0.1, 0.1]])
    for how in ("mean", "cvar"):
        assert aggregate(x, how)[0] == 0.1  # bit for bit, where sum(x) / 3 is not


@pytest.mark.parametrize("how", ["mean", "cvar"])
def test_k_copies_without_noise_equal_plain_exploration(robot, how, tiny_config):
    plain_cfg = tiny_config(exploration={"ensemble": 1})
    cfg = tiny_config(exploration={"ensemble": 3, "ensemble_source": "noise", "aggregate": how})
    engine = make()
    sim = SimParams.default(robot)
    plain = explore(Problem.build(plain_cfg, robot), engine, sim, np.random.default_rng(5))
    spec = Problem.build(cfg, robot).ensemble
    members = member_source(spec, sim, None, np.random.default_rng(9))
    ens = explore(Problem.build(cfg, robot), engine, sim, np.random.default_rng(5), members=members)
    assert np.array_equal(plain.genome, ens.genome)
    assert plain.fitness == ens.fitness
    assert np.array_equal(plain.population_fitness, ens.population_fitness)
    assert ens.rollouts == 3 * plain.rollouts


def test_fresh_noise_each_generation_member_zero_is_the_estimate(robot, tiny_config):
    cfg = tiny_config(
        exploration={
            "ensemble": 4,
            "ensemble_source": "noise",
            "ensemble_mass_sd": 0.2,
            "ensemble_lag_jitter": 2,
        }
    )
    spec = Problem.build(cfg, robot).ensemble
    estimate = SimParams(robot.default_masses[None] + 1.0, np.full((1, 8), 5))
    draw = member_source(spec, estimate, None, pass_rng(3, 1, ENSEMBLE))
    a, b = draw(), draw()
    assert len(a) == 4
    for m in (a, b):  # member 0 is the estimate; the others are noisy, inside the prior
        assert np.array_equal(m.masses[0], estimate.masses[0])
        assert np.array_equal(m.lags[0], estimate.lags[0])
        assert (m.masses >= robot.default_masses).all()
        assert (m.masses <= robot.default_masses + 3.0).all()
        assert (np.abs(m.lags - 5) <= 2).all()
    assert not np.array_equal(a.masses[1:], b.masses[1:])  # drawn afresh
    again = member_source(spec, estimate, None, pass_rng(3, 1, ENSEMBLE))
    assert np.array_equal(again().masses, a.masses)  # reproducible from the seed


def test_noisy_ensemble_cycle_is_reproducible_and_thread_independent(robot, tiny_config):
    cfg = tiny_config(
        run={"passes": 2},
        exploration={
            "ensemble": 3,
            "ensemble_mass_sd": 0.1,
            "ensemble_lag_jitter": 1,
            "aggregate": "cvar",
        },
    )
    spec = TargetSpec("t", robot.default_masses + 0.5, np.array([1, 2, 3, 0, 1, 2, 0, 1]))
    results = []
    for threads in (1, 2):
        engine = make(threads)
        target = SimulatedTarget(robot, spec, engine)
        results.append([r for r, _ in run_cycle(Problem.build(cfg, robot), engine, target)])
    for a, b in zip(*results):
        assert np.array_equal(a.controller, b.controller)
        assert a.predicted_distance == b.predicted_distance
        assert a.predicted_sd == b.predicted_sd
        assert a.predicted_sd > 0
        assert np.array_equal(a.top_estimates, b.top_estimates)
        assert a.exploration.rollouts == 3 * a.exploration.evaluations


@pytest.mark.parametrize("source", ["estimation", "both"])
def test_estimation_sourced_ensembles_run(robot, source, tiny_config):
    cfg = tiny_config(
        exploration={"ensemble": 3, "ensemble_source": source, "ensemble_mass_sd": 0.05}
    )
    engine = make()
    spec = TargetSpec("t", robot.default_masses + 0.3, np.zeros(8, dtype=int))
    records = [
        r
        for r, _ in run_cycle(
            Problem.build(cfg, robot), engine, SimulatedTarget(robot, spec, engine)
        )
    ]
    assert len(records) == 2
    assert records[0].top_estimates.shape[1] == 17
    assert np.array_equal(records[0].top_estimates[0], records[0].estimation.genome)
    assert all(np.isfinite(r.predicted_distance) for r in records)


def test_plain_exploration_predicts_its_simulated_distance(robot, tiny_config):
    cfg = tiny_config(run={"passes": 1}, exploration={"ensemble": 1})  # the paper's
    engine = make()
    spec = TargetSpec("t", robot.default_masses, np.zeros(8, dtype=int))
    ((record, _),) = list(
        run_cycle(Problem.build(cfg, robot), engine, SimulatedTarget(robot, spec, engine))
    )
    assert record.predicted_distance == record.sim_distance
    assert record.predicted_sd == 0.0


def test_sensitivity_is_zero_without_perturbation_and_grows_with_it(robot, engine):
    controller = np.zeros(68)
    controller[60:68] = 0.6  # a constant crouch: a smooth, non-chaotic motion
    spreads = distance_spread(
        robot,
        engine,
        controller,
        SimParams.default(robot),
        40,
        6,
        np.random.default_rng(0),
        (0.0, 1e-4, 1e-3, 1e-2),
    )
    sd = [s.sd for s in spreads[:4]]
    assert sd[0] == 0.0  # K exact copies of a deterministic simulation
    assert 0 < sd[1] < sd[2] < sd[3]
    assert [s.name for s in spreads] == [*perturbation_names((0.0, 1e-4, 1e-3, 1e-2))]
    assert spreads[-1].name == "lag_1"


def test_robust_preset_resolves_to_a_valid_ensemble():
    runs, config = resolve("robust", None)
    assert runs >= 10
    assert config.exploration.ensemble > 1
    assert config.exploration.population == 100 and config.exploration.generations == 30
    assert config.exploration.aggregate == "cvar"
    assert config.exploration.trust_misfit == 0.0  # as published: the trust rule off


@pytest.mark.parametrize(
    ("section", "match"),
    [
        ({"ensemble": 0}, r"\[exploration\] ensemble must be in \[1, 10000\]"),
        ({"ensemble_source": "prior"}, r"ensemble_source must be one of noise, estimation"),
        ({"aggregate": "max"}, r"aggregate must be one of mean, cvar, got 'max'$"),
        ({"cvar_fraction": 0.0}, r"cvar_fraction must be in \(0, 1\]"),
        ({"ensemble_mass_sd": -0.1}, r"ensemble_mass_sd must be in \[0, 1000\]"),
    ],
)
def test_bad_ensemble_settings_are_refused(section, match, tiny_config):
    with pytest.raises(ConfigError, match=match):
        tiny_config(exploration=section)
