"""Statistics of a replication, as pure functions over arrays (SPEC §10's claims)."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as sps


def welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Welch's unequal-variance t-test of two samples.

    Args:
        a: (n,) first sample.
        b: (m,) second sample.

    Returns:
        ``(t, p)``: the statistic and the two-sided p-value; NaN for samples of fewer
        than two values or with no variance at all.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 2 or b.size < 2 or (a.var() == 0 and b.var() == 0):
        return math.nan, math.nan
    result = sps.ttest_ind(a, b, equal_var=False)
    return float(result.statistic), float(result.pvalue)


def welch_per_pass(sim: np.ndarray, target: np.ndarray) -> np.ndarray:
    """p-values of Welch tests between simulated and target distances, pass by pass.

    Args:
        sim: (runs, passes) simulated distances.
        target: (runs, passes) target distances.

    Returns:
        (passes,) p-values.
    """
    return np.array([welch(sim[:, p], target[:, p])[1] for p in range(sim.shape[1])])


def first_pass_not_significant(p_values: np.ndarray, alpha: float = 0.05) -> int | None:
    """The first pass (from 1) from which every p-value is above ``alpha``, or None."""
    ok = np.asarray(p_values) > alpha
    for i in range(len(ok)):
        if ok[i:].all():
            return i + 1
    return None


def lag_recovery(lags: np.ndarray, truth: np.ndarray, tolerance: int = 1) -> np.ndarray:
    """Share of (run, sensor) pairs whose lag estimate is within ``tolerance`` steps.

    Args:
        lags: (runs, passes, 8) estimated lags.
        truth: (8,) true lags.
        tolerance: allowed error in steps.

    Returns:
        (passes,) shares in [0, 1]; NaN where no lag is estimated (no sensor).
    """
    err = np.abs(np.asarray(lags) - np.asarray(truth)[None, None, :])
    if err.shape[0] == 0 or err.shape[2] == 0:  # no run or no lag: nothing to recover
        return np.full(err.shape[1], np.nan)
    return (err <= tolerance).mean(axis=(0, 2))


def mass_error(increases: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Mean absolute error of the mass-increase estimates, per pass and body.

    Args:
        increases: (runs, passes, 9) estimated mass increases (kg).
        truth: (9,) true increases (kg).

    Returns:
        (passes, 9) mean absolute errors (kg).
    """
    return np.abs(np.asarray(increases) - np.asarray(truth)[None, None, :]).mean(axis=0)


def mean_sd(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and sample standard deviation over the first axis (sd 0 for one sample)."""
    x = np.asarray(x, dtype=float)
    sd = x.std(axis=0, ddof=1) if x.shape[0] > 1 else np.zeros(x.shape[1:])
    return x.mean(axis=0), sd
