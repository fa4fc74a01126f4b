"""The sections of a configuration: frozen settings, every default from the paper (SPEC).

Also the names each choice allows (optimizers, ensemble sources and aggregates, trial
choices): the layers above implement them and import these names from here.
"""

from __future__ import annotations

from dataclasses import dataclass

from eea.robot.parameters import Parameter

OPTIMIZERS = ("ga", "multistart", "multistart_sparse")
"""``[estimation] optimizer``: the searches of `eea.cycle.estimation`."""
DRIVES = ("closed_loop", "replay")
"""``[estimation] drive``: what a candidate simulator's network reads (`eea.cycle.estimation`)."""
METRICS = ("rolling_mean", "smoothed")
"""``[estimation] metric``: how two series are compared (`eea.cycle.metrics`)."""
GUIDES = ("fitness", "continuous")
"""``[estimation] guide``: what the CMA-ES moves climb (`eea.search.alternating`)."""
STARTS = ("recorded", "keyframe")
"""``[estimation] start``: where a candidate's rollouts of a trial start (`eea.cycle`)."""
SOURCES = ("noise", "estimation", "both", "uncertainty")
"""``[exploration] ensemble_source``: where ensemble members come from (`eea.cycle.ensemble`)."""
CHANGE_CHECKS = ("off", "retest")
"""The values of ``[trial] change_check`` (`eea.cycle.change`)."""
MISFIT_CHECKS = ("off", "restarts")
"""The values of ``[estimation] misfit_check`` (`eea.cycle.misfit`)."""
FIND_MISSING = ("off", "library")
"""The values of ``[estimation] find_missing`` (`eea.cycle.additions`)."""
HEDGES = ("off", "sources")
"""The values of ``[exploration] hedge`` (`eea.cycle.hedge`)."""
EXPLORATION_STARTS = ("random", "champion")
"""The values of ``[exploration] start`` (`eea.cycle.change.recovery_seeds`)."""
AGGREGATES = ("mean", "cvar")
"""``[exploration] aggregate``: how K distances become one fitness (`eea.cycle.ensemble`)."""


@dataclass(frozen=True)
class RunSettings:
    """The ``[run]`` section.

    Attributes:
        passes: estimation-exploration cycles (each costs one target trial).
        seed: the run's only seed.
        threads: physics threads (0: every core). Results do not depend on it.
        transfer_tolerance: stop early once |target - sim| <= tolerance * |sim| for the
            pass's controller (0: never).
        stall_passes: stop early once the estimation fitness has not improved for this
            many passes (0: never).
        misfit_stop: stop early once this many passes in a row ended in a ``misfit`` that
            ``[estimation] misfit_check`` confirmed (independent searches agree that no
            declared simulator explains the trials: the seed paper's "no point continuing
            in simulation"; 0: never; docs/spec.md §16).
        engine: rollout engine: ``auto`` (compiled where available), ``c`` or ``numpy``.
            Results agree to rounding (1e-9 over 50 steps), not bit for bit, because the
            engines' tanh differ in the last bit.
    """

    passes: int = 20
    seed: int = 0
    threads: int = 0
    transfer_tolerance: float = 0.0
    stall_passes: int = 0
    misfit_stop: int = 0
    engine: str = "auto"


@dataclass(frozen=True)
class ExplorationSettings:
    """The ``[exploration]`` section: the controller search.

    Attributes:
        population: genomes per generation.
        generations: generations per pass (the initial population is the first).
        steps: control steps of an evaluation (and of a target trial).
        ensemble: K, simulators each controller is scored in (1: the paper, ``--preset
            paper``; `eea.cycle.ensemble`).
        ensemble_source: where the members come from: ``uncertainty`` (the default: the
            prior before the first estimate, then the estimate's spreads), ``noise``
            (the paper's preset; Gaussian noise around the estimate), ``estimation`` or
            ``both``.
        ensemble_mass_sd: SD of the Gaussian noise on every body's mass (kg).
        ensemble_lag_jitter: largest jitter of every lag (steps, uniform in -j..j).
        ensemble_spread_floor: smallest SD of an ``uncertainty`` member's parameter, as a
            share of its range (0: a parameter the trials pin exactly is not perturbed).
        trust_misfit: explore in the estimate alone (no ensemble) in the pass after an
            estimation whose misfit, 1 - fitness over every recorded trial, is at most
            this (1e-8: every recorded sensor series reproduced to 1e-8 on average, what
            an exact estimate of a deterministic target scores; `eea.cycle.trust`). 0
            never trusts (``--preset paper``; a noisy robot's estimate never fits so).
        aggregate: how K distances become one fitness: ``mean`` or ``cvar`` (the mean
            of the worst ``cvar_fraction`` of the members; ``eea replicate --preset
            robust``).
        cvar_fraction: share of the worst members that ``cvar`` averages.
        hedge: ``off`` or ``sources`` (needs ``[estimation] misfit_check``): a pass after
            a confirmed misfit explores in the estimate, over the prior (domain
            randomisation) or in the unchanged model, whichever the earlier trials of
            each walked farthest on average, an untried one first (`eea.cycle.hedge`).
        start: what a pass's exploration in the estimate starts from: ``random``
            genomes (the paper) or ``champion``: from pass 2, a population holding the
            champion (the farthest trial on the target so far) in place of one random
            genome, so the search goes on from the best gait found (after a change it
            starts so either way; `eea.cycle.change.recovery_seeds`).
    """

    population: int = 100
    generations: int = 30
    steps: int = 1000
    ensemble: int = 4
    ensemble_source: str = "uncertainty"
    ensemble_mass_sd: float = 0.0
    ensemble_lag_jitter: int = 0
    ensemble_spread_floor: float = 0.02
    trust_misfit: float = 1e-8
    aggregate: str = "mean"
    cvar_fraction: float = 0.5
    hedge: str = "off"
    start: str = "random"


@dataclass(frozen=True)
class EstimationSettings:
    """The ``[estimation]`` section: the simulator search.

    Attributes:
        population: genomes per generation.
        generations: generations per pass.
        header: initial steps of each series compared by the rolling mean metric.
        window: width of the rolling window (odd).
        max_mass_increase: largest mass increase a gene encodes (kg).
        max_lag: largest sensor lag a gene encodes (steps).
        optimizer: the search: ``multistart`` (the default: sweeps of every lag between
            CMA-ES runs on the continuous parameters, from carried hypotheses and a fresh
            restart every pass, 1.5 times the GA's evaluations, `eea.search.multistart`),
            ``multistart_sparse`` (the same with one more candidate for a truth that is
            mostly the model, most unknowns at the model's values and on their range's
            bound: the model as it is, its unknowns freed one at a time,
            `eea.search.sparse`; docs/spec.md §7, measured in docs/results/measurements
            §6) or ``ga`` (the paper's GA; ``--preset paper``; docs/spec.md §7).
        drive: what each candidate's network reads over the header: ``replay`` (the
            default: the inputs the target's network recorded, so every candidate makes
            the target's commands and only the physics is compared; a noisy robot's sensor
            noise then cannot send the simulated walk elsewhere; docs/spec.md §7, §14) or
            ``closed_loop`` (its own simulated sensors, the paper; ``--preset paper``).
        metric: ``rolling_mean`` (the paper: the windowed mean of absolute differences) or
            ``smoothed`` (the absolute windowed mean difference: measurement noise is
            averaged over the window before it counts).
        start: where each candidate's rollout of a trial starts: ``recorded`` (the pose
            the target measured at the trial's start, where its recording carries one,
            else the start keyframe) or ``keyframe`` (always the start keyframe, the
            paper's assumption of a robot that starts every trial from the same pose;
            docs/spec.md §14).
        guide: what the CMA-ES moves of ``alternating`` and ``multistart`` climb:
            ``continuous`` (the default: the same rolling mean metric over the
            continuous-valued inputs alone, from the same rollouts: binary touch readings
            make the fitness a staircase of plateaus, the angles a slope that leads to the
            truth) or ``fitness`` (the fitness itself). The estimate is still the genome
            of best fitness, and the lag sweeps still compare fitness (docs/spec.md §7).
        uncertainty_tolerance: how far below the best fitness a parameter value still
            counts as consistent with the recordings, for each parameter's spread
            (`eea.cycle.uncertainty`).
        parameters: the unknowns (``[[estimation.parameters]]``, `eea.robot.parameters`), in
            gene order; empty: every mass body's mass increase in [0, max_mass_increase]
            and every sensor's lag in [0, max_lag] (the paper's 17 for the quadruped).
        trial_parameters: unknowns that take their own value in every trial
            (``[[estimation.trial_parameters]]``, the same tables; not lags, and no field an
            unknown of ``parameters`` also writes): a floor whose friction changes from
            trial to trial. Each trial's value is fitted on a grid of ``trial_levels``
            values over the range (`eea.cycle.trial_values`, docs/spec.md §14); empty (the
            default): every trial shares one simulator.
        trial_levels: grid values of each trial parameter's range (a trial's fit is a
            step function of a friction, with plateaus ~1% of it wide, that 7 values
            miss; docs/results/measurements §7); every candidate is scored at its own
            best values, ``trial_levels`` rollouts per trial, parameter and candidate.
        misfit_check: ``off`` or ``restarts``: an estimate that fits the trials worse than
            the target fits itself (a ``misfit``, or short of it from pass 1) gets two
            more searches from scratch; where the best two agree, the status says
            ``misfit`` (no declared simulator explains the trials: a wrong model), where
            they do not, ``unconverged`` (the search's shortfall); the estimate is the
            best search's (`eea.cycle.misfit`, docs/spec.md §16).
        find_missing: ``off`` or ``library`` (needs ``misfit_check``): after a confirmed
            misfit, add the one difference of a library nobody declared (a servo's kp or
            kv, armature, dry friction, contact softness) that pays for itself on trials
            left out of its fit, and explore and estimate with it from the next pass
            (`eea.cycle.additions`, docs/spec.md §16).
    """

    population: int = 100
    generations: int = 30
    header: int = 20
    window: int = 5
    max_mass_increase: float = 3.0
    max_lag: int = 20
    optimizer: str = "multistart"
    uncertainty_tolerance: float = 1e-4
    drive: str = "replay"
    metric: str = "rolling_mean"
    start: str = "recorded"
    guide: str = "continuous"
    parameters: tuple[Parameter, ...] = ()
    trial_parameters: tuple[Parameter, ...] = ()
    trial_levels: int = 25
    misfit_check: str = "off"
    find_missing: str = "off"


@dataclass(frozen=True)
class ControllerSettings:
    """The ``[controller]`` section: the network's size.

    Its inputs and outputs come from the robot's sensors and actuators.

    Attributes:
        hidden: recurrent hidden neurons (the paper: 3).
    """

    hidden: int = 3


@dataclass(frozen=True)
class TrialSettings:
    """The ``[trial]`` section: how target trials are made.

    Attributes:
        timeout_s: seconds one target trial may take.
        retries: further attempts after a failed trial (0: the run stops at the first).
        retests: further trials of a pass's controller when its first trial walked
            farther than the champion so far: the champion is then the controller with the
            farthest mean over its trials (each retest is a target trial, and a recording
            the estimation uses; 0: one trial per pass, as in the paper).
        change_check: ``off`` (the paper: the target never changes) or ``retest``: from
            pass 2 on, each pass ends by trying the champion again, and a retest that does
            not repeat the champion's latest trial (beyond the target's own noise) is a
            change of the target: the cycle then forgets the trials before it
            (`eea.cycle.change`; one more target trial per pass).
    """

    timeout_s: float = 600.0
    retries: int = 0
    retests: int = 0
    change_check: str = "off"


@dataclass(frozen=True)
class BaselineSettings:
    """The ``[baselines]`` section (used by ``eea replicate``).

    Attributes:
        no_estimation_trials: controllers evolved in the default simulator and transferred.
        target_generations: generation budget of evolution on the target (population as in
            exploration; the initial population is the first generation).
        noise_simulators: K, the prior simulators each noise-injection evaluation averages
            (and each domain-randomisation controller's).
        best_of: N, the controllers of the domain-randomisation and oracle baselines, each
            tried once on the target (best of N at equal target trials).
    """

    no_estimation_trials: int = 5
    target_generations: int = 90
    noise_simulators: int = 4
    best_of: int = 5
