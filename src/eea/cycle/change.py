"""Whether the target changed mid-run: the champion retried (docs/spec.md §15).

A robot can break in the middle of a run (a motor dies, a sensor sticks, the floor
changes), unannounced. Its trials are then no longer trials of one robot, and a cycle
that fits all of them together is pulled between two robots. The estimate's own
predictions cannot tell (the estimation compares 20 steps, and an estimate that is close
but not exact predicts a new trial's whole series about as badly as a changed robot does:
docs/results/measurements/damage), but a repeated trial can: ``[trial] change_check =
"retest"`` ends every pass from the second on by trying the champion again (after the
pass's own controller, so that whichever trial is the first after a change, a retest
against a trial from before it follows in the same pass), and compares the new recording
with the champion's latest one over the whole trial.

* On a deterministic target an unchanged robot repeats its recording exactly (score 0);
  any score above `CHANGE_EXACT` is a change.
* A noisy target repeats itself only up to its noise. The first retest measures that
  noise (it cannot be judged: nothing says how noisy the target is); later ones declare a
  change only above `CHANGE_MARGIN` times the largest score the unchanged retests had.

After a change the cycle forgets the trials before it: the estimation fits the trials
after the reference trial (the last one known to be from before), and the champion is
the farthest of those (the old champion's retest and the pass's own controller). A
retest that found no change is a copy of a trial already fitted (exactly, on a
deterministic target), so the estimation leaves it out: on an unchanged deterministic
target the run explores, estimates and selects exactly as without the check, one target
trial dearer per pass.

While the cycle recovers from a change it does not retest for `RECOVERY_TRIALS` trials:
once the champion's latest trial is known to be on the changed robot (the retest that
found the change, or a trial after it), a retest only watches for a further change and
costs a trial that would otherwise try a controller evolved for the changed robot, where
the baselines try a new controller with every trial (docs/results/measurements/damage).
A champion whose latest trial may be from before the change (the pass's own trial in the
pass that found it) is still retested, so that a walk of the intact robot is not kept as
the champion; where that retest finds the same change again, the trials count from it. A
further change in those trials is found when the retests resume.

Measured (docs/results/measurements/damage): on noisy targets (the realistic and high
levels of `eea.study.noisy_targets`) one retest cannot tell a change from the noise, by
its series or by its walk; `CHANGE_MARGIN` is set so that it does not raise false
changes there, and the check's power is on deterministic targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eea.config import Config
from eea.cycle.metrics import rolling_mean_fitness
from eea.cycle.state import CycleState
from eea.cycle.trial import Recording, Target

CHANGE_EXACT = 1e-9
"""A retest score above which a deterministic target has changed (0 where it has not)."""

CHANGE_MARGIN = 3.0
"""On a noisy target: how many times the largest unchanged score a change must score."""

CHANGE_WINDOW = 5
"""The rolling window of the score (steps; the smoothed metric, so sensor noise averages)."""

RECOVERY_TRIALS = 3
"""Target trials after the retest that found a change in which no retest is made while the
champion's latest trial is known to be after the change (`recovering`)."""


def change_score(reference: Recording, retest: Recording) -> float:
    """How differently a controller's retest went: 1 - the fitness of one against the other.

    The smoothed rolling mean metric (`rolling_mean_fitness`) over every step both
    trials recorded (a trial that fell is shorter): 0 for identical series, and at least
    1 where one fell and the other did not (or at another step).

    Args:
        reference: the controller's latest earlier trial ((steps, inputs) sensors).
        retest: its new trial.

    Returns:
        The score, >= 0 (1 - fitness); 1 where the two share fewer steps than the window.
    """
    steps = min(len(reference.sensors), len(retest.sensors))
    if steps < CHANGE_WINDOW:
        return 1.0
    a = np.asarray(reference.sensors[:steps], dtype=np.float64)[None]
    b = np.asarray(retest.sensors[:steps], dtype=np.float64)[None]
    fitness = float(np.asarray(rolling_mean_fitness(a, b, steps, CHANGE_WINDOW, True)).ravel()[0])
    if reference.fell != retest.fell:  # one fell and the other did not, or not at one step
        return max(1.0, 1.0 - fitness)
    return max(0.0, 1.0 - fitness)


def noise_level(scores: list[float]) -> float:
    """The largest score of the unchanged retests so far (NaN before any)."""
    finite = [s for s in scores if math.isfinite(s)]
    return max(finite) if finite else math.nan


def detected(score: float, noise: float) -> bool:
    """Whether a retest's score says the target changed.

    Args:
        score: the retest's `change_score`.
        noise: `noise_level` of the earlier unchanged retests (NaN: this is the first,
            which only measures the noise).
    """
    if not math.isfinite(noise):
        return False
    return score > max(CHANGE_EXACT, CHANGE_MARGIN * noise)


def fitted(
    recordings: tuple[Recording, ...], since: int, skipped: frozenset[int]
) -> list[Recording]:
    """The trials the estimation fits: from trial ``since`` on, the skipped retests left out.

    Args:
        recordings: every target trial so far, trial 1 first.
        since: the first trial after the latest detected change (1: none detected).
        skipped: the (1-based) trials that were retests without a change.
    """
    return [r for i, r in enumerate(recordings, 1) if i >= since and i not in skipped]


@dataclass(frozen=True)
class ChangeCheck:
    """The change check's outcome at a pass's end.

    Attributes:
        retest: the champion's retest (None: no check this pass).
        score: its `change_score` (NaN: none).
        found: whether it detected a change.
        since: the first trial the estimation fits from now on.
        skipped: the retests finding no change, left out of the estimation.
        noise: the largest unchanged score so far.
        champion: (distance, pass, sd, trials) of the champion before this pass's own
            controller is compared with it: the state's, or after a change the retest's
            walk (the old champion on the new robot; NaN and pass 0 where it fell).
        champion_trial: that champion's latest trial (0: none).
    """

    retest: Recording | None
    score: float
    found: bool
    since: int
    skipped: frozenset[int]
    noise: float
    champion: tuple[float, int, float, int]
    champion_trial: int


def recovering(state: CycleState) -> bool:
    """Whether the pass after ``state`` recovers from a change without retesting.

    True within `RECOVERY_TRIALS` trials after the latest retest that found a change (the
    change, or the same change again: the retest of a champion of unknown side), where the
    champion's latest trial is the retest that found the change or a later trial (known
    to be on the changed robot); False before any change, and for a champion of unknown
    side or none.
    """
    if state.found_at == 0 or state.champion_trial < state.change_at:
        return False
    return len(state.recordings) - state.found_at < RECOVERY_TRIALS


def recovery_seeds(state: CycleState, seeded: bool) -> np.ndarray | None:
    """The controllers a pass's exploration starts from beside random ones: the champion.

    After a change the champion is the farthest trial after it (`check_change`): a
    controller that walks on the changed robot. Seeding the exploration with it refines
    that gait in the diagnosed simulator instead of evolving one from nothing; elitism
    keeps it unless the search finds one that walks farther there (docs/spec.md §15).
    With ``[exploration] start = "champion"`` every pass after the first starts so.

    Args:
        state: the cycle before the pass.
        seeded: whether this pass starts from the champion (a change was found and the
            pass has a diagnosis, or ``[exploration] start = "champion"``).

    Returns:
        (1, weights) the champion where the pass is seeded and there is a champion (no
        trial yet, or every trial a fall: none); None otherwise (the exploration starts
        from random controllers, as the paper's).
    """
    if not seeded or state.champion is None:
        return None
    return np.asarray(state.champion, dtype=np.float64)[None]


def check_change(config: Config, state: CycleState, target: Target, tried: int) -> ChangeCheck:
    """Retry the champion (else the latest earlier trial's controller) where the check is on.

    Called after the pass's own trials, so that the first trial after a change, whoever
    made it, is followed in the same pass by a retest against a trial from before it. A
    change is placed just after the reference trial: the estimation fits the trials from
    the next one on (this pass's own among them).

    Args:
        config: the run's configuration (``[trial] change_check``, ``[exploration] steps``).
        state: the cycle before the pass.
        target: the target (one trial spent where the check is on, from pass 2).
        tried: the trials this pass has made so far (its controller's and their retests).

    Returns:
        The outcome; with the check off, in pass 1 or while `recovering`, no trial and the
        state's values.
    """
    kept = (
        state.best_target_distance,
        state.best_pass,
        state.best_target_sd,
        state.best_target_trials,
    )
    if config.trial.change_check != "retest" or not state.recordings or recovering(state):
        return ChangeCheck(
            None, math.nan, False, state.since, state.skipped, state.change_noise, kept,
            state.champion_trial,
        )  # fmt: skip
    at = state.champion_trial or len(state.recordings)
    reference = state.recordings[at - 1]
    retest = target.trial(reference.controller, config.exploration.steps)
    index = len(state.recordings) + tried + 1
    score = change_score(reference, retest)
    if not detected(score, state.change_noise):
        noise = noise_level([state.change_noise, score])
        latest = index if state.champion_trial else 0
        skipped = state.skipped | {index}
        return ChangeCheck(retest, score, False, state.since, skipped, noise, kept, latest)
    walked = retest.walked  # the old champion on the new robot
    if state.champion_trial and math.isfinite(walked):
        champ, latest = (walked, state.best_pass, 0.0, 1), index
    else:
        champ, latest = (math.nan, 0, math.nan, 0), 0
    return ChangeCheck(
        retest, score, True, at + 1, state.skipped, state.change_noise, champ, latest
    )
