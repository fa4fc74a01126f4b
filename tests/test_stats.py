"""Statistics of the claims table, against hand-computed values."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from eea.study.stats import first_pass_not_significant, lag_recovery, mass_error, mean_sd, welch


def test_welch_against_a_hand_value():
    a, b = [1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0, 10.0]
    # by hand: var_a / n_a = (5/3) / 4, var_b / n_b = 10 / 5
    va, vb = 5 / 3 / 4, 2.0
    t_hand = (2.5 - 6.0) / math.sqrt(va + vb)  # -2.25144
    df = (va + vb) ** 2 / (va**2 / 3 + vb**2 / 4)  # Welch-Satterthwaite: 5.5208
    assert df == pytest.approx(5.520787746, rel=1e-9)
    t, p = welch(np.array(a), np.array(b))
    assert t == pytest.approx(t_hand, rel=1e-12)
    assert p == pytest.approx(0.069133593, rel=1e-7)  # two-sided, t(5.52)


def test_welch_is_undefined_without_samples_or_variance():
    assert all(math.isnan(v) for v in welch(np.array([1.0]), np.array([2.0, 3.0])))
    assert all(math.isnan(v) for v in welch(np.ones(4), np.ones(4)))


def test_first_pass_from_which_differences_stay_insignificant():
    assert first_pass_not_significant(np.array([0.01, 0.2, 0.03, 0.4, 0.5])) == 4
    assert first_pass_not_significant(np.array([0.2, 0.3])) == 1
    assert first_pass_not_significant(np.array([0.2, 0.01])) is None
    assert first_pass_not_significant(np.array([0.01, np.nan])) is None


def test_lag_recovery_share_on_a_made_up_set():
    truth = np.array([15, 7, 19, 4, 10, 5, 18, 16])
    lags = np.tile(truth, (2, 3, 1)).astype(float)  # 2 runs, 3 passes
    lags[0, 0, :4] += 5  # pass 1, run 1: 4 sensors far off
    lags[1, 0, 0] += 1  # within one step: counts as recovered
    lags[1, 1, 7] -= 2  # pass 2, run 2: one sensor two steps off
    np.testing.assert_array_equal(lag_recovery(lags, truth), [12 / 16, 15 / 16, 1.0])


def test_lag_recovery_of_a_robot_with_no_lag_is_nan_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "Mean of empty slice" would fail here
        shares = lag_recovery(np.zeros((2, 3, 0)), np.zeros(0))
    assert shares.shape == (3,) and np.isnan(shares).all()


def test_mass_error_per_body_and_pass():
    truth = np.arange(9, dtype=float)
    est = np.tile(truth, (2, 2, 1))
    est[0, 1, 3] += 1.0
    est[1, 1, 3] -= 3.0
    err = mass_error(est, truth)
    assert err.shape == (2, 9)
    np.testing.assert_array_equal(err[0], 0.0)
    assert err[1, 3] == 2.0 and err[1].sum() == 2.0


def test_mean_and_sample_sd():
    m, sd = mean_sd(np.array([[1.0, 2.0], [3.0, 6.0]]))
    np.testing.assert_array_equal(m, [2.0, 4.0])
    np.testing.assert_allclose(sd, [math.sqrt(2), math.sqrt(8)])
