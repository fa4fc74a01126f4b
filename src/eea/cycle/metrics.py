"""Fitness measures: forward distance (SPEC §5), the rolling mean metric (SPEC §7), a miss.

A trial's miss (`miss`, docs/spec.md §8) is what the early stop and the trust compare.
"""

from __future__ import annotations

import math

import numpy as np

FORWARD_X = (0, 1.0)
"""The paper's forward direction: +x (axis 0, sign +1)."""


def forward_distance(com: np.ndarray, forward: tuple[int, float] = FORWARD_X) -> np.ndarray:
    """Forward displacement of the centre of mass, last state minus first (m).

    Args:
        com: (..., steps + 1, 3) centre-of-mass paths.
        forward: (axis, sign) of the forward direction (``[robot] forward``; +x default).

    Returns:
        (...) distances.
    """
    com = np.asarray(com)
    axis, sign = forward
    d = com[..., -1, axis] - com[..., 0, axis]
    return d if sign > 0 else -d


FALL_SCORE = -1.0e6
"""What a controller that falls scores in a search, plus the share of the rollout it stood
(`fallen_score`): below any walk, so a controller that falls is never selected over one
that does not, and among those that fall the one that stood longest leads."""


def fallen_score(fell: np.ndarray, steps: int) -> np.ndarray:
    """The search fitness of controllers that fell in some of their k simulators.

    Args:
        fell: (n, k) the state index of each rollout's fall (`eea.robot.health`; -1: none).
        steps: control steps of a rollout.

    Returns:
        (n,) `FALL_SCORE` plus the mean share of the rollouts stood (a rollout that did not
        fall stood all of it); use it where ``(fell >= 0).any(axis=1)``.
    """
    fell = np.asarray(fell)
    stood = np.where(fell < 0, steps, fell) / max(steps, 1)
    return FALL_SCORE + stood.mean(axis=1)


def rolling_mean_fitness(
    actual: np.ndarray,
    observed: np.ndarray,
    header: int = 20,
    window: int = 5,
    smoothed: bool = False,
) -> np.ndarray:
    """The rolling mean metric of the paper (its equations 1 and 2), as an exact mean.

    With ``r = window // 2``::

        d(i, j, k) = mean_{t = k - r .. k + r} |actual[i, t, j] - observed[..., i, t, j]|
        f = 1 - mean of d over controllers i, sensors j and centres k = r .. header-1-r

    so that every window lies inside the first ``header`` steps, and ``f = 1`` exactly for
    identical series. ``smoothed`` takes the mean inside the absolute value instead,
    ``d(i, j, k) = |mean_t (actual - observed)|``: a difference is averaged over the
    window before it counts, so independent measurement noise of SD s costs about
    s / sqrt(window) instead of s (``[estimation] metric = "smoothed"``).

    Args:
        actual: (c, steps, n) series recorded on the target, one per controller.
        observed: (..., c, steps, n) series of candidate simulators for the same
            controllers.
        header: how many initial steps are compared (``steps >= header``).
        window: width of the rolling window, odd, ``1 <= window <= header``.
        smoothed: the absolute value of the windowed mean difference (see above).

    Returns:
        (...) one fitness per leading index of ``observed``.
    """
    actual = np.asarray(actual, dtype=np.float64)
    observed = np.asarray(observed, dtype=np.float64)
    if actual.ndim != 3 or observed.shape[-3:-2] != actual.shape[:1]:
        raise ValueError(
            f"actual must be (c, steps, n) and observed (..., c, steps, n) with the same c; "
            f"got {actual.shape} and {observed.shape}"
        )
    if actual.shape[2] != observed.shape[-1]:
        raise ValueError(f"sensor counts differ: {actual.shape[2]} and {observed.shape[-1]}")
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be a positive odd number, got {window}")
    if not window <= header <= min(actual.shape[1], observed.shape[-2]):
        raise ValueError(
            f"header must lie in [window, steps] = [{window}, "
            f"{min(actual.shape[1], observed.shape[-2])}], got {header}"
        )
    diff = actual[:, :header] - observed[..., :header, :]  # (..., c, h, n)
    if not smoothed:
        diff = np.abs(diff)
    windows = np.lib.stride_tricks.sliding_window_view(diff, window, axis=-2)
    d = windows.mean(axis=-1)  # (..., c, h - w + 1, n): one value per window centre
    if smoothed:
        d = np.abs(d)
    return 1.0 - d.mean(axis=(-3, -2, -1))


def miss(target: float, sim: float) -> float:
    """|target - sim| / |sim|: a trial's miss as a share of its prediction.

    A prediction of 0 is missed by nothing if the target walked 0 too, else by inf. The early
    stop (``[run] transfer_tolerance``) compares this number.
    """
    if target == sim:
        return 0.0
    return abs(target - sim) / abs(sim) if sim != 0 else math.inf
