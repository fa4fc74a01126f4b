"""Which controller to try on the target (``[exploration] trial_choice``, docs/spec.md §8).

The paper tries the best controller of the exploration. Its follow-up (Bongard, Zykov &
Lipson 2006) tries the controller that makes the candidate models disagree most, so that
each target trial tells the estimation as much as possible. Three rules, each choosing one
controller of the exploration's final population (one target trial per pass either way):

* ``best``: the best (the paper);
* ``disagreement``: the one whose predicted sensor series over the first ``header`` steps
  disagree most across the K best distinct models of the last estimation;
* ``best_informative``: among the controllers that walk at least half as far as the best
  in the current simulator, the one with the largest disagreement (so the trial still
  tests a useful gait).

Disagreement of a controller: the variance across the K models of each delivered sensor
value, averaged over steps and sensors. Before the first estimation there are no models,
and every rule tries the best.
"""

from __future__ import annotations

import numpy as np

from eea.config.sections import TRIAL_RULES as RULES

USEFUL_SHARE = 0.5
"""``best_informative`` considers controllers walking at least this share of the best."""


def disagreement(series: np.ndarray) -> np.ndarray:
    """How much K models disagree about each controller's sensor series.

    Args:
        series: (n, K, steps, sensors) delivered sensor series of n controllers in K models.

    Returns:
        (n,) the variance across models (ddof 0), mean over steps and sensors.
    """
    s = np.asarray(series, dtype=np.float64)
    if s.ndim != 4:
        raise ValueError(f"series must be (n, K, steps, sensors), got {s.shape}")
    return s.var(axis=1).mean(axis=(1, 2))


def pick(rule: str, distances: np.ndarray, disagreements: np.ndarray | None) -> int:
    """The index of the controller a rule tries.

    Args:
        rule: one of `RULES`.
        distances: (n,) fitness of the candidates in the current simulator, best first.
        disagreements: (n,) their disagreement, or None before the first estimation.

    Returns:
        An index into the candidates (ties go to the better distance).
    """
    if rule not in RULES:
        raise ValueError(f"trial_choice must be one of {', '.join(RULES)}, got {rule!r}")
    d = np.asarray(distances, dtype=np.float64)
    best = int(np.argmax(np.where(np.isfinite(d), d, -np.inf)))
    if rule == "best" or disagreements is None:
        return best
    score = np.asarray(disagreements, dtype=np.float64).copy()
    if rule == "best_informative":
        useful = np.isfinite(d) & (d >= USEFUL_SHARE * d[best]) if d[best] > 0 else d >= d[best]
        score[~useful] = -np.inf
    score[~np.isfinite(d)] = -np.inf
    top = np.flatnonzero(score == score.max())
    return int(top[np.argmax(d[top])])
