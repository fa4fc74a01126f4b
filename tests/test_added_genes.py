"""Additions the estimation refines as genes (`eea.cycle.added_genes`), written exactly."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from eea.cycle.added_genes import refined, widened
from eea.cycle.additions import as_change, augmented, gene
from eea.cycle.estimation import estimate
from eea.cycle.scoring import estimation_fitness
from eea.robot.reality import Change, exact_xml
from eea.rollout import make_engine
from eea.search.base import SearchResult
from tests.test_additions import WEAK_SERVOS, _problem, _target, _trials


def test_every_library_kind_is_a_gene_where_the_engines_write_what_the_edit_does():
    model = _problem().robot.model  # the quadruped: position servos, kp 80, kv 5
    q = gene(model, Change("servo_kp", "*", (56.0,)))
    assert (q.kind, q.name, q.low, q.high) == ("actuator_gain", "*", 0.5, 1.2)  # a factor
    q = gene(model, Change("servo_kv", "knee_left", (3.0,)))
    assert (q.kind, q.name, q.low, q.high) == ("servo_kv", "knee_left", 1.25, 15.0)  # kv 5
    for kind, low, high in [("joint_armature", 0, 0.06), ("geom_solref", 0.01, 0.08)]:
        q = gene(model, as_change(kind, "*", 0.02))
        assert (q.kind, q.name, q.low, q.high) == (kind, "*", low, high)  # absolute
    assert gene(model, Change("actuator_gear", "*", (0.8,))) is None  # servos, not motors
    softer = mujoco.MjModel.from_xml_string(
        _problem().robot.mjcf.replace("<geom ", '<geom solref="0.02 0.5" ', 1)
    )
    assert gene(softer, as_change("geom_solref", "*", 0.03)) is None  # the edit writes ratio 1


ADDITIONS = [
    ("servo_kp", "*", 56.3),
    ("servo_kv", "knee_left", 3.1),
    ("joint_armature", "*", 0.013),
    ("joint_frictionloss", "hip_front", 0.2),
    ("geom_solref", "*", 0.031),
]


@pytest.mark.parametrize("engine", ["auto", "numpy"])
@pytest.mark.parametrize(("kind", "name", "value"), ADDITIONS)
def test_the_widened_search_scores_the_model_its_values_are_written_into(engine, kind, name, value):
    # narrow(wide) gives the declared genome back, and the additions it returns, written
    # into the model, are the simulator the widened search scored, to the bit
    problem, rollout = _problem(), make_engine(engine, 1)
    trials = _trials(problem, _target(problem, WEAK_SERVOS))
    wide = widened(problem, (as_change(kind, name, value),))
    assert wide.problem.space.n_genes == problem.space.n_genes + 1
    genome = problem.space.encode(np.array([[1.2, 0.0]]))[0]
    g = wide.wide(genome)
    factor = wide.problem.space.decode(g[None])[0][-1]
    assert factor * wide.base[0] == pytest.approx(value, rel=1e-12)
    g[-1] = 0.1234567
    narrowed, added = wide.narrow(SearchResult(g, 0.0, 0, 0, 0, g[None], np.zeros(1)))
    np.testing.assert_array_equal(narrowed.genome, genome)
    q = wide.problem.space.parameters[-1]
    expected = wide.base[0] * (q.low + (q.high - q.low) * 1.1234567 / 2)
    assert added[0].value[0] == pytest.approx(expected, rel=1e-12)
    scored = estimation_fitness(wide.problem, rollout, trials)(g[None])[0][0]
    written = estimation_fitness(augmented(problem, added), rollout, trials)(genome[None])[0][0]
    assert scored == written


def test_refining_the_addition_fits_better_than_holding_it_and_never_worse():
    problem, engine = _problem(), make_engine("auto", 1)
    trials = _trials(problem, _target(problem, WEAK_SERVOS))
    held = (Change("servo_kp", "*", (54.0,)),)  # 0.675 of the model's 80; the truth 0.7
    rng = np.random.default_rng(0)
    found = estimate(augmented(problem, held), engine, trials, rng)
    better, added = refined(problem, engine, trials, found, held, np.random.default_rng(1))
    assert better.fitness > found.fitness and better.genome.shape == found.genome.shape
    assert abs(added[0].value[0] - 56.0) < abs(54.0 - 56.0) / 2
    assert better.evaluations > found.evaluations  # both searches counted
    # nothing refinable: the estimate as it was
    assert refined(problem, engine, trials, found, (), rng) == (found, ())


def test_an_additions_model_keeps_every_digit_and_a_targets_keeps_mujocos_six():
    spec = mujoco.MjSpec.from_string(
        '<mujoco><worldbody><body><joint name="j"/><geom size=".1"/></body></worldbody>'
        '<actuator><motor joint="j" gear="150"/></actuator></mujoco>'
    )
    value = 150 * 0.9004123456789
    spec.actuators[0].gear[0] = value
    with exact_xml():
        exact = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert exact.actuator_gear[0, 0] == value
    assert mujoco.MjModel.from_xml_string(spec.to_xml()).actuator_gear[0, 0] == 135.062


def test_two_additions_on_one_field_stay_edits_in_their_order():
    problem = _problem()
    both = (Change("servo_kp", "*", (60.0,)), Change("servo_kp", "hip_front", (70.0,)))
    assert widened(problem, both) is None
    one = widened(problem, (both[0], Change("joint_armature", "*", (0.01,))))
    assert one.genes == (0, 1) and one.problem.space.n_genes == problem.space.n_genes + 2
