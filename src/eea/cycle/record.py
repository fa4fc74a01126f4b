"""What one pass of the cycle produced (`PassRecord`), and its progress reports (SPEC §8)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.cycle.fault import Diagnosis
from eea.cycle.metrics import forward_distance
from eea.cycle.trial import Recording
from eea.robot.reality import Change
from eea.robot.simparams import SimParams
from eea.rollout import RolloutResult
from eea.search.base import SearchResult


@dataclass(frozen=True)
class Progress:
    """One generation done (for progress displays).

    Attributes:
        pass_index: the pass, from 1.
        phase: ``"exploration"`` or ``"estimation"``.
        generation: the generation (or the multistart search's stage) just done, from 1.
        generations: generations (stages) in the phase.
        best_fitness: the best fitness so far in the phase.
        unit: what ``generation`` counts: ``generation`` or ``stage``.
    """

    pass_index: int
    phase: str
    generation: int
    generations: int
    best_fitness: float
    unit: str = "generation"


ProgressFn = Callable[[Progress], None]


@dataclass(frozen=True)
class PassRecord:
    """Everything one pass produced (SPEC §8).

    Attributes:
        index: the pass, from 1.
        controller: (weights,) C_i, the controller tried on the target (the exploration's
            best).
        exploration: that search's outcome (fitness: simulated distance in the GA).
        simulator: the simulator the exploration used (batch 1).
        sim: the rollout of C_i in that simulator (its "simulated twin").
        recording: the target trial of C_i.
        estimation: this pass's estimation outcome (genome: the new best estimate).
        parameters: (p,) the decoded estimate, one value per estimated parameter.
        names: (p,) their passes.csv columns.
        integer: (p,) True for the whole-numbered ones (lags).
        lag_sensors: the sensor each lag parameter delays, in column order.
        target_trials: target trials spent so far.
        predicted_distance: the exploration ensemble's mean distance of C_i over a fresh
            draw of K members (m); the simulated distance when K = 1.
        predicted_sd: their SD (m); 0 when K = 1.
        top_estimates: (m, p) the estimation's best distinct genomes, best first.
        spreads: (p,) each parameter's spread around the estimate (kg, steps), from a
            profile of the estimation fitness (`eea.cycle.uncertainty`).
        spread_evaluations: candidates that profile evaluated.
        estimate_status: whether the estimate can be trusted (`estimate_status`): ``ok``,
            ``ambiguous`` or ``misfit`` (and ``unconverged`` with ``[estimation]
            misfit_check``, `eea.cycle.misfit`).
        best_target_distance: the champion: the farthest any controller tried so far
            walked on the target, this pass's included, as the mean over its trials (m;
            NaN while no trial measured it; a controller with a trial that fell is never
            the champion; `eea.cycle.champion`).
        best_pass: the pass whose controller that was (0 while there is none).
        retests: the further trials of C_i (``[trial] retests``, where its first trial
            walked farther than the champion), in order; empty otherwise.
        best_target_sd: the SD of the champion's distances over its trials (0 for one).
        best_target_trials: the champion's trials.
        repeat_fitness: how well this pass's trials of C_i fit each other
            (`eea.cycle.estimation.repeat_fitness`; NaN without retests).
        trusted: whether the pass explored in the estimate alone because the last
            estimate fitted every trial (``[exploration] trust_misfit``, `eea.cycle.trust`).
        change_retest: the champion's retest at the pass's end (``[trial] change_check
            = "retest"``, `eea.cycle.change`; the pass's last trial), or None.
        change_score: its `change_score` against the champion's latest trial (NaN: none).
        change_detected: whether it says the target changed.
        change_since: the first trial the estimation fitted (1 until a change; then the
            retest that found it).
        change_skipped: the trials left out as retests finding no change (1-based).
        change_noise: the largest score of the unchanged retests so far (NaN: none).
        champion_trial: the champion's latest trial after the pass (0: no champion).
        change_at: the retest that found the latest change (0: none).
        before_change: (p,) the decoded estimate from before it (None: none).
        change_diagnosis: what broke, from the trials after it (`eea.cycle.diagnosis`;
            None before any change).
        misfit_searches: the best fitness of each search of ``[estimation]
            misfit_check``, the pass's own first (`eea.cycle.misfit`; empty where the
            pass was not checked).
        added: the differences nobody declared the simulator has from the next pass on
            (``[estimation] find_missing``, `eea.cycle.additions`).
        explored_from: where the pass's controller was explored: ``estimate`` (the
            cycle's own), ``randomised`` or ``model`` (``[exploration] hedge``,
            `eea.cycle.hedge`).
    """

    index: int
    controller: np.ndarray
    exploration: SearchResult
    simulator: SimParams
    sim: RolloutResult
    recording: Recording
    estimation: SearchResult
    parameters: np.ndarray
    names: tuple[str, ...]
    integer: np.ndarray
    target_trials: int
    predicted_distance: float
    predicted_sd: float
    top_estimates: np.ndarray
    spreads: np.ndarray | None = None
    spread_evaluations: int = 0
    best_target_distance: float = float("nan")
    best_pass: int = 0
    estimate_status: str = "ok"
    retests: tuple[Recording, ...] = ()
    best_target_sd: float = float("nan")
    best_target_trials: int = 0
    repeat_fitness: float = float("nan")
    trusted: bool = False
    lag_sensors: tuple[str, ...] = ()
    change_retest: Recording | None = None
    change_score: float = float("nan")
    change_detected: bool = False
    change_since: int = 1
    change_skipped: frozenset[int] = frozenset()
    change_noise: float = float("nan")
    champion_trial: int = 0
    change_at: int = 0
    before_change: np.ndarray | None = None
    change_diagnosis: Diagnosis | None = None
    misfit_searches: tuple[float, ...] = ()
    added: tuple[Change, ...] = ()
    explored_from: str = "estimate"

    @property
    def increases(self) -> np.ndarray:
        """The estimate's mass increases (kg), in column order."""
        return self.parameters[[n.startswith("mass_increase_") for n in self.names]]

    @property
    def lags(self) -> np.ndarray:
        """The estimate's lags (steps), in column order."""
        return self.parameters[self.integer].astype(np.int64)

    @property
    def sim_distance(self) -> float:
        """Forward distance of C_i in the simulator it was evolved in (m)."""
        return float(forward_distance(self.sim.com[0], self.forward))

    @property
    def target_distance(self) -> float:
        """Forward distance of C_i on the target (m), up to its fall where it fell."""
        return self.recording.distance

    @property
    def target_fell(self) -> int:
        """The control step at which C_i's trial fell (-1: it did not)."""
        return self.recording.fell

    @property
    def forward(self) -> tuple[int, float]:
        """The forward axis and sign the distances are measured along."""
        return self.recording.forward
