"""[estimation] guide = "continuous": CMA-ES climbs the continuous inputs' fit, keeps fitness."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.metrics import rolling_mean_fitness
from eea.cycle.problem import Problem
from eea.cycle.scoring import continuous_inputs, estimation_fitness, guided_fitness
from eea.errors import ConfigError
from eea.robot.wiring import IN_TOUCH
from eea.rollout import NumpyEngine
from eea.runs.targets import SimulatedTarget, load_target
from eea.search.multistart import multistart_search
from tests.conftest import make_tiny_config
from tests.test_multistart import LAG, SPACE, WRONG

TRUTH = np.full(3, -0.6)


def needle(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The landscape binary touch readings make, measured on random targets (§6).

    The fitness: a wide wrong basin (0.97) and, at the truth, a needle 0.05 gene units
    wide (a touch reading changes step the moment a mass is that far off). The guide (the
    continuous inputs' fit): one smooth slope down from the truth.
    """
    x, lag = g[:, :3], SPACE.decode(g)[:, 3]
    d = np.sqrt(((x - TRUTH) ** 2).sum(axis=1))
    wrong = 0.97 * np.exp(-((x - WRONG) ** 2).sum(axis=1) / (2 * 0.35**2))
    fitness = np.where(d < 0.05, 1.0 - d, wrong) - 0.01 * np.abs(lag - 7)
    guide = 1.0 - 0.01 * d - 0.01 * np.abs(lag - 7)
    return fitness, np.zeros(len(g), bool), guide


def _chain(evaluate, seed: int, passes: int = 3) -> float:
    carried = np.r_[WRONG, LAG][None]  # an earlier pass left the estimate in the trap
    for p in range(1, passes + 1):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(p, 1)))
        g, f, spent, _ = multistart_search(evaluate, SPACE, 1550, 50, rng, carried)
        assert spent == 1550
        carried = g
    return float(f[0])


@pytest.mark.parametrize("seed", range(4))
def test_the_guide_finds_a_needle_the_fitness_alone_cannot(seed):
    unguided = _chain(lambda g: needle(g)[:2], seed)
    guided = _chain(needle, seed)
    assert unguided < 0.971  # the restarts never land within 0.05 of the truth
    assert guided > 0.99  # CMA-ES followed the slope into the needle, and kept it


def test_the_estimate_is_the_fittest_genome_not_the_best_guided():
    def misleading(g):
        f, bad, guide = needle(g)
        return f, bad, -guide  # a guide that points away from the truth

    carried = np.r_[TRUTH, LAG][None]
    g, f, _, _ = multistart_search(misleading, SPACE, 400, 10, np.random.default_rng(0), carried)
    assert f[0] == 1.0 and np.array_equal(g[0], carried[0])  # the truth is never given up


def _trial(guide: str, rng):
    problem = Problem.build(make_tiny_config(estimation={"drive": "replay", "guide": guide}))
    spec = load_target("paper")
    target = SimulatedTarget(problem.robot, spec, NumpyEngine(1))
    recordings = [target.trial(rng.uniform(-1, 1, problem.robot.shape.weights), 40)]
    truth = problem.space.encode(spec.truth(problem.robot, problem.space))[0]
    return problem, recordings, truth


def test_the_continuous_guide_scores_the_angles_alone_from_the_same_rollouts(rng):
    problem, recordings, truth = _trial("continuous", rng)
    mask = continuous_inputs(problem)
    kinds = problem.robot.wiring.in_kind
    assert np.array_equal(mask, kinds != IN_TOUCH) and mask.any() and not mask.all()
    engine = NumpyEngine(1)
    space = problem.space
    values = space.decode(truth)[0]
    heavy = space.encode(np.where(space.is_mass, np.clip(values + 0.8, 0.0, 3.0), values))[0]
    genomes = np.vstack([truth, heavy])
    fitness, bad, guide = guided_fitness(problem, engine, recordings)(genomes)
    assert fitness[0] == 1.0 and guide[0] == 1.0 and not bad.any()
    plain, _ = estimation_fitness(problem, engine, recordings)(genomes)
    assert np.array_equal(plain, fitness)  # the guide changes nothing the fitness says
    est = problem.config.estimation
    sensed = engine.rollout(
        problem.robot,
        problem.space.simulators(heavy[None]),
        recordings[0].controller[None],
        est.header,
        inputs=recordings[0].sensors[None],
    ).sensors
    actual = recordings[0].sensors[None, : est.header]
    expected = rolling_mean_fitness(actual[..., mask], sensed[None][..., mask], est.header)
    assert guide[1] == pytest.approx(float(expected[0]), abs=1e-12)
    plain = {"drive": "replay", "guide": "fitness"}
    plain_problem = Problem.build(make_tiny_config(estimation=plain))
    _, _, same = guided_fitness(plain_problem, engine, recordings)(genomes)
    assert np.array_equal(same, fitness)  # guide = "fitness": the guide is the fitness


def test_an_unknown_guide_is_refused():
    with pytest.raises(ConfigError, match="guide must be one of fitness, continuous"):
        make_tiny_config(estimation={"guide": "angles"})
