"""The paper's 17-gene coding and the application of masses to a model."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from eea.robot.build import build_robot
from eea.robot.simparams import SimParams, apply_to_model, paper_space, scaled_inertia

_ROBOT = build_robot()


def test_decoding_hits_the_ends_of_its_ranges_exactly(robot):
    space = paper_space(robot)
    inc, lags = space.split(space.decode(np.array([[-1.0] * 17, [1.0] * 17, [0.0] * 17])))
    np.testing.assert_array_equal(inc[0], 0.0)
    np.testing.assert_array_equal(inc[1], 3.0)
    np.testing.assert_array_equal(inc[2], 1.5)
    np.testing.assert_array_equal(lags[0], 0)
    np.testing.assert_array_equal(lags[1], 20)
    np.testing.assert_array_equal(lags[2], 10)
    assert lags.dtype == np.int64


def test_every_lag_is_reachable_and_rounding_is_nearest(robot):
    space = paper_space(robot)
    genes = np.linspace(-1, 1, 2001)
    g = np.zeros((genes.size, 17))
    g[:, 9] = genes
    _, lags = space.split(space.decode(g))
    assert set(lags[:, 0]) == set(range(21))
    expected = np.rint((genes + 1) / 2 * 20)
    np.testing.assert_array_equal(lags[:, 0], expected)


@given(
    st.lists(st.floats(0, 3), min_size=9, max_size=9),
    st.lists(st.integers(0, 20), min_size=8, max_size=8),
)
def test_encode_then_decode_recovers_the_values(increases, lags):
    space = paper_space(_ROBOT)
    inc, lg = space.split(space.decode(space.encode(space.join(increases, lags))))
    np.testing.assert_allclose(inc[0], increases, atol=1e-12)
    np.testing.assert_array_equal(lg[0], lags)


def test_simulators_add_increases_to_default_masses(robot):
    space = paper_space(robot)
    sims = space.simulators(np.ones((2, 17)))
    np.testing.assert_array_equal(sims.masses, np.tile(robot.default_masses + 3.0, (2, 1)))
    np.testing.assert_array_equal(sims.lags, 20)


def test_inertia_scales_with_mass_and_constants_follow(robot):
    masses = robot.default_masses * np.array([2.0, 1, 1, 1, 1, 1, 1, 1, 3.0])
    model = apply_to_model(robot, masses)
    ids = robot.body_ids
    np.testing.assert_allclose(model.body_inertia[ids[0]], 2 * robot.model.body_inertia[ids[0]])
    np.testing.assert_allclose(model.body_inertia[ids[8]], 3 * robot.model.body_inertia[ids[8]])
    np.testing.assert_allclose(scaled_inertia(robot, masses[None])[0], model.body_inertia[ids])
    # mj_setConst ran: the torso's subtree mass is the new total
    assert model.body_subtreemass[ids[0]] == masses.sum()


def test_simparams_refuses_bad_shapes_and_lags(robot):
    import pytest

    with pytest.raises(ValueError, match="lags"):
        SimParams(robot.default_masses[None], np.full((1, 8), -1))
    with pytest.raises(ValueError, match="batch"):
        SimParams(robot.default_masses[None], np.zeros((2, 8)))
