"""How well the recordings pin each estimated parameter (docs/spec.md §7).

After each estimation, every parameter is profiled: with the others held at the best
estimate, the parameter is moved over a grid of its range (masses: `MASS_POINTS` values
from 0 to the largest increase; lags: every whole lag) and each candidate is scored on all
recordings so far. The values whose fitness lies within ``tolerance`` of the best are those
the recordings cannot tell from the estimate; the parameter's spread is the root mean
square distance of those values from the estimate:

    sd_i = sqrt(mean over {v : f(v) >= f_best - tolerance} of (v - v_best)^2)

A lag the recordings pin has sd 0; a mass they cannot see (a flat profile) has an sd near
that of the whole range (0.87 kg for 0-3 kg around its middle). The profile is local (one
parameter at a time, the others fixed), so it shows what the data leaves open around the
estimate, not a full posterior.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eea.robot.simparams import EstimationSpace

MASS_POINTS = 13
"""Grid values of each mass profile (0, 0.25, ..., 3 kg at the defaults)."""


def profile_sd(values: np.ndarray, fitness: np.ndarray, best: float, tolerance: float) -> float:
    """The spread of the values the fitness cannot tell from the best.

    Args:
        values: (G,) the parameter's grid values, decoded (kg or steps).
        fitness: (G,) the fitness with the parameter at each value.
        best: the estimate's decoded value.
        tolerance: how far below the best fitness a value still counts as consistent.

    Returns:
        The root mean square distance from ``best`` of the consistent values (0 if none
        but the estimate itself is).
    """
    f = np.asarray(fitness, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    top = float(np.max(f))
    ok = np.isfinite(f) & (f >= top - tolerance)
    if not ok.any():
        return 0.0
    return float(np.sqrt(np.mean((v[ok] - best) ** 2)))


def parameter_spreads(
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    genome: np.ndarray,
    space: EstimationSpace,
    tolerance: float,
) -> tuple[np.ndarray, int]:
    """Profile every gene of the best estimate and return each parameter's spread.

    Args:
        evaluate: (k, p) genomes -> ((k,) fitness, (k,) unstable); one batched call.
        genome: (p,) the best estimate.
        space: the estimation's parameters (continuous ones get `MASS_POINTS` grid
            values over their range, whole-numbered ones every value).
        tolerance: see `profile_sd`.

    Returns:
        ``(sd, evaluations)``: (p,) spreads in each parameter's unit (kg, steps, ...),
        and the candidates evaluated.
    """
    g = np.clip(np.asarray(genome, dtype=np.float64), -1.0, 1.0)
    n = g.shape[0]
    low, high, integer = space.low, space.high, space.is_lag
    grids = [
        np.arange(lo, hi + 1, dtype=np.float64) if whole else np.linspace(lo, hi, MASS_POINTS)
        for lo, hi, whole in zip(low, high, integer)
    ]
    spans = np.where(high > low, high - low, np.where(integer, 1.0, 1.0))
    candidates, owner = [], []
    for i, grid in enumerate(grids):
        block = np.tile(g, (len(grid), 1))
        block[:, i] = (grid - low[i]) / spans[i] * 2.0 - 1.0  # the gene decoding to each value
        candidates.append(block)
        owner += [i] * len(grid)
    batch = np.concatenate([g[None], *candidates])  # the estimate itself first
    fitness, bad = evaluate(batch)
    fitness = np.where(bad, -np.inf, fitness)
    own, fitness = fitness[0], fitness[1:]
    owner_arr = np.array(owner)
    best_values = low + (g + 1.0) / 2.0 * (high - low)
    best_values[integer] = np.rint(best_values[integer])
    sd = np.empty(n)
    for i in range(n):
        sel = owner_arr == i
        f, v = fitness[sel], grids[i]
        on_grid = np.isclose(v, best_values[i], rtol=0.0, atol=1e-12)
        if on_grid.any():  # the estimate is a grid value: it has its own fitness
            f = np.where(on_grid, np.maximum(f, own), f)
        else:
            f, v = np.append(f, own), np.append(v, best_values[i])
        sd[i] = profile_sd(v, f, best_values[i], tolerance)
    return sd, len(batch)
