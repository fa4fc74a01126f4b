"""The rolling mean metric and forward distance."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.metrics import rolling_mean_fitness


def test_identical_series_score_exactly_one():
    rng = np.random.default_rng(0)
    actual = rng.uniform(-1, 1, (3, 30, 8))
    observed = np.broadcast_to(actual, (4, 2, 3, 30, 8))
    f = rolling_mean_fitness(actual, observed)
    assert f.shape == (4, 2)
    np.testing.assert_array_equal(f, 1.0)


def test_hand_computed_example():
    # c = 1 controller, n = 1 sensor, header 5, window 3: centres k = 1, 2, 3
    actual = np.zeros((1, 5, 1))
    observed = np.array([1.0, 0.0, 0.0, 0.0, 2.0]).reshape(1, 5, 1)
    # windows: |1,0,0| -> 1/3, |0,0,0| -> 0, |0,0,2| -> 2/3; mean 1/3; f = 2/3
    f = rolling_mean_fitness(actual, observed, header=5, window=3)
    assert f == pytest.approx(2.0 / 3.0, abs=1e-15)


def test_two_controllers_two_sensors_by_hand():
    actual = np.zeros((2, 4, 2))
    observed = np.zeros((2, 4, 2))
    observed[1, :, 0] = 1.0  # controller 2, sensor 1 always off by 1
    # header 4, window 1: d is |diff| at each of 4 steps; mean over 2*4*2 = 16 values: 4/16
    f = rolling_mean_fitness(actual, observed, header=4, window=1)
    assert f == pytest.approx(1 - 4 / 16)


def test_only_the_header_counts():
    actual = np.zeros((1, 50, 8))
    observed = np.zeros((1, 50, 8))
    observed[0, 20:] = 5.0
    assert rolling_mean_fitness(actual, observed, header=20, window=5) == 1.0
    assert rolling_mean_fitness(actual, observed, header=21, window=5) < 1.0


def test_larger_mismatch_scores_lower():
    actual = np.zeros((1, 20, 8))
    near, far = np.full((1, 20, 8), 0.1), np.full((1, 20, 8), 0.5)
    f = rolling_mean_fitness(actual, np.stack([near, far]))
    assert f[0] > f[1]
    np.testing.assert_allclose(f, [0.9, 0.5])


@pytest.mark.parametrize(
    ("header", "window", "match"),
    [(20, 4, "odd"), (20, 0, "odd"), (4, 5, "header"), (31, 5, "header")],
)
def test_bad_header_or_window_is_refused(header, window, match):
    a = np.zeros((1, 30, 8))
    with pytest.raises(ValueError, match=match):
        rolling_mean_fitness(a, a, header=header, window=window)


def test_mismatched_controllers_are_refused():
    with pytest.raises(ValueError, match="same c"):
        rolling_mean_fitness(np.zeros((2, 20, 8)), np.zeros((3, 20, 8)))


def test_the_smoothed_metric_averages_a_difference_before_it_counts():
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (2, 40, 3))
    for smoothed in (False, True):
        assert rolling_mean_fitness(a, a[None], 40, 5, smoothed)[0] == 1.0
        # a constant offset counts in full either way
        off = rolling_mean_fitness(a, (a + 0.1)[None], 40, 5, smoothed)[0]
        assert off == pytest.approx(0.9)
    sign = np.where(np.arange(40) % 2 == 0, 1.0, -1.0)[None, :, None]  # +e, -e, +e, ...
    flicker = (a + 0.1 * sign)[None]
    assert rolling_mean_fitness(a, flicker, 40, 5)[0] == pytest.approx(0.9)
    assert rolling_mean_fitness(a, flicker, 40, 5, True)[0] == pytest.approx(1 - 0.1 / 5)
    noisy = (a + rng.normal(0, 0.05, a.shape))[None]  # E|mean of 5| = s sqrt(2 / pi / 5)
    got = 1 - rolling_mean_fitness(a, noisy, 40, 5, True)[0]
    assert got == pytest.approx(0.05 * np.sqrt(2 / np.pi / 5), rel=0.15)
