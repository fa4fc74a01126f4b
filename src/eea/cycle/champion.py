"""The champion: the controller that walked farthest on the target, and how sure that is.

Without retests every controller is tried once and the champion is the farthest single
trial. A noisy target makes that an optimistic draw, so ``[trial] retests = R`` tries a
pass's controller R more times when its first trial walked farther than the champion: the
champion is then the controller with the farthest *mean* over its trials, reported with
their SD and count (passes.csv ``best_target_distance``, ``best_target_sd``,
``best_target_trials``).
"""

from __future__ import annotations

import math

import numpy as np


def champion(best: float, best_pass: int, distance: float, index: int) -> tuple[float, int]:
    """The champion after a pass: this pass's controller if it walked farther on average.

    Args:
        best: the champion's target distance before the pass (NaN: none).
        best_pass: its pass (0: none).
        distance: this pass's controller's mean target distance over its trials (NaN
            where the target cannot measure it).
        index: this pass.

    Returns:
        ``(best_target_distance, best_pass)``; ties keep the earlier pass.
    """
    if math.isfinite(distance) and (best_pass == 0 or distance > best):
        return float(distance), index
    return best, best_pass


def worth_retesting(best: float, best_pass: int, distance: float) -> bool:
    """Whether a first trial this far may make its controller the champion."""
    return champion(best, best_pass, distance, best_pass + 1)[1] != best_pass


def spread(distances: list[float]) -> tuple[float, float]:
    """Mean and SD (ddof 1) of a controller's target distances (m).

    Equal distances (a single trial, a deterministic target) give exactly that distance
    and 0, not the rounding of a mean.
    """
    d = np.asarray(distances, dtype=np.float64)
    if len(d) == 0 or not np.isfinite(d).all():
        return math.nan, math.nan
    if (d == d[0]).all():
        return float(d[0]), 0.0
    return float(d.mean()), float(d.std(ddof=1))
