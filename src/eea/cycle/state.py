"""The cycle's state between passes: what the next pass needs, and what a resume restores."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eea.cycle.fault import Diagnosis
from eea.cycle.trial import Recording
from eea.robot.reality import Change


def mean_of(total: float, n: int) -> float:
    """``total / n``, NaN for no values."""
    return total / n if n else float("nan")


@dataclass(frozen=True)
class CycleState:
    """Where the cycle stands between two passes: everything it needs to go on.

    The random generators need no state of their own: pass p's are derived from the seed
    and p (`pass_rng`), so a cycle resumed at pass p draws exactly what it would have.

    Attributes:
        passes_done: passes finished.
        recordings: the target trials of those passes, in order.
        best_estimate: (p,) the last pass's best estimation genome, or None before pass 1.
        top_estimates: (m, p) the last estimation's best distinct genomes (the first is
            ``best_estimate``), or None before pass 1.
        estimation_population: (pop, p) the last estimation's final population, best
            first (the multistart search carries its hypotheses from it), or None before
            pass 1.
        best_fitness: the best estimation fitness so far (for the stall criterion).
        stalled: passes since the estimation fitness last improved.
        finished: whether an early-stop criterion ended the cycle.
        best_target_distance: the champion's target distance so far (m; NaN: none yet).
        best_pass: the champion's pass (0: none yet).
        best_target_sd: the SD of its distances over its trials.
        best_target_trials: its trials.
        champion: (weights,) the champion's controller, or None before pass 1.
        spreads: (p,) the last estimate's spreads, or None before pass 1 (the
            ``uncertainty`` ensemble draws from them).
        last_gap: |target - sim| / |sim| of the last pass's trial (its miss as a share of
            what the simulator it was explored in predicted; inf before pass 1 or for a
            prediction of 0 missed; see `miss`): ``[run] transfer_tolerance`` compares it.
        last_fitness: the last pass's estimation fitness (-inf before pass 1;
            ``[exploration] trust_misfit`` bounds 1 - it).
        repeat_sum: the sum of the repeat fitness of the passes with retests so far, in
            pass order, and ``repeat_passes`` their number: their mean is the target's
            repeat fitness (`estimate_status` on a noisy target).
        since: the first trial after the latest change ``[trial] change_check`` detected
            (1: none; the estimation fits the trials from it on, `eea.cycle.change`).
        skipped: the (1-based) trials that were change retests finding no change (copies
            of a fitted trial, left out of the estimation).
        champion_trial: the champion's latest trial (1-based; 0: no champion).
        change_noise: the largest score of the unchanged change retests (NaN: none yet).
        change_at: the retest that found the latest change (its trial, 1-based; 0: none).
        found_at: the latest retest that found a change, that one or the same change
            again (its trial; 0: none): recovery counts from it (`eea.cycle.change`).
        before_change: (p,) the decoded estimate before that change, or None (what the
            diagnosis changes, `eea.cycle.diagnosis`).
        change_diagnosis: the last pass's diagnosis (`eea.cycle.fault.Diagnosis`), or
            None: none yet, or a resumed run, which makes it again from the rest.
        misfits: passes in a row, up to the last, whose estimate was a ``misfit``
            (``[run] misfit_stop`` compares it).
        added: the differences nobody declared that the simulator has from the next pass
            on (``[estimation] find_missing``, `eea.cycle.additions`).
        sources: each pass's exploration source and its first trial's walk on the target
            (m; NaN: it fell), pass 1 first (``[exploration] hedge``, `eea.cycle.hedge`).
    """

    passes_done: int = 0
    recordings: tuple[Recording, ...] = ()
    best_estimate: np.ndarray | None = None
    top_estimates: np.ndarray | None = None
    estimation_population: np.ndarray | None = None
    best_fitness: float = -np.inf
    stalled: int = 0
    finished: bool = False
    best_target_distance: float = float("nan")
    best_pass: int = 0
    best_target_sd: float = float("nan")
    best_target_trials: int = 0
    champion: np.ndarray | None = None
    spreads: np.ndarray | None = None
    last_gap: float = math.inf
    last_fitness: float = -math.inf
    repeat_sum: float = 0.0
    repeat_passes: int = 0
    since: int = 1
    skipped: frozenset[int] = frozenset()
    champion_trial: int = 0
    change_noise: float = float("nan")
    change_at: int = 0
    found_at: int = 0
    before_change: np.ndarray | None = None
    change_diagnosis: Diagnosis | None = None
    misfits: int = 0
    added: tuple[Change, ...] = ()
    sources: tuple[tuple[str, float], ...] = ()

    @property
    def repeat_fitness(self) -> float:
        """The mean repeat fitness so far (NaN before any pass with retests)."""
        return mean_of(self.repeat_sum, self.repeat_passes)
