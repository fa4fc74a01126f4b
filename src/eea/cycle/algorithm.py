"""The estimation-exploration algorithm (SPEC §8): the cycle of the two searches.

No I/O here: the cycle yields one `eea.cycle.record.PassRecord` per pass and reports
progress through an optional callback; the caller decides what to store and show. The
searches live in `eea.cycle.exploration` and `eea.cycle.estimation`, what they share in
`eea.search.base`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from eea.config import Config
from eea.cycle.added_genes import refined
from eea.cycle.additions import augmented, missing_after
from eea.cycle.champion import champion, spread, worth_retesting
from eea.cycle.change import check_change, fitted, recovery_seeds
from eea.cycle.diagnosis import after_change, damaged_exploration, state_diagnosis
from eea.cycle.estimation import (
    estimate,
    estimate_spreads,
    estimate_status,
    repeat_fitness,
    top_estimates,
)
from eea.cycle.exploration import explore_pass
from eea.cycle.hedge import choose_source, explore_source
from eea.cycle.metrics import miss
from eea.cycle.misfit import RESTARTS, check_misfit
from eea.cycle.problem import Problem
from eea.cycle.record import PassRecord, Progress, ProgressFn
from eea.cycle.state import CycleState, mean_of
from eea.cycle.stuck import with_stuck
from eea.cycle.trial import Recording, Target
from eea.cycle.trust import trusts
from eea.rollout import Engine
from eea.search.base import ESTIMATION, pass_rng
from eea.search.multistart import STAGES


def _next_state(config: Config, state: CycleState, record: PassRecord) -> CycleState:
    fitness = record.estimation.fitness
    before = -np.inf if record.change_detected else state.best_fitness  # a new robot
    stalled = state.stalled + 1 if fitness <= before else 0
    tol = config.run.transfer_tolerance
    last_gap = miss(record.target_distance, record.sim_distance)
    transferred = tol > 0 and last_gap <= tol
    stall = config.run.stall_passes
    misfits = state.misfits + 1 if record.estimate_status == "misfit" else 0
    no_model = config.run.misfit_stop > 0 and misfits >= config.run.misfit_stop
    return CycleState(
        passes_done=record.index,
        recordings=(
            *state.recordings,
            record.recording,
            *record.retests,
            *_one(record.change_retest),
        ),
        best_estimate=record.estimation.genome,
        top_estimates=record.top_estimates,
        estimation_population=record.estimation.population,
        best_fitness=max(before, fitness),
        stalled=stalled,
        finished=transferred or (stall > 0 and stalled >= stall) or no_model,
        best_target_distance=record.best_target_distance,
        best_pass=record.best_pass,
        best_target_sd=record.best_target_sd,
        best_target_trials=record.best_target_trials,
        champion=record.controller if record.best_pass == record.index else state.champion,
        spreads=record.spreads,
        last_gap=last_gap,
        last_fitness=fitness,
        **_repeat(state, record.repeat_fitness),
        since=record.change_since,
        skipped=record.change_skipped,
        champion_trial=record.champion_trial,
        change_noise=record.change_noise,
        change_at=record.change_at,
        found_at=record.target_trials if record.change_detected else state.found_at,
        before_change=record.before_change,
        change_diagnosis=record.change_diagnosis,
        misfits=misfits,
        added=record.added,
        sources=(*state.sources, (record.explored_from, record.recording.walked)),
    )


def _one(recording: Recording | None) -> tuple[Recording, ...]:
    return () if recording is None else (recording,)


def _repeat(state: CycleState, value: float) -> dict[str, float | int]:
    """The repeat fitness sum and count with this pass's value (NaN: none) added."""
    if not math.isfinite(value):
        return {"repeat_sum": state.repeat_sum, "repeat_passes": state.repeat_passes}
    return {"repeat_sum": state.repeat_sum + value, "repeat_passes": state.repeat_passes + 1}


def run_cycle(
    problem: Problem,
    engine: Engine,
    target: Target,
    progress: ProgressFn | None = None,
    start: CycleState | None = None,
) -> Iterator[tuple[PassRecord, CycleState]]:
    """The estimation-exploration cycle: one (record, state after it) per pass, as each ends.

    Pass i explores in the current simulator (pass 1: the default), tries the best
    controller once on the target, then estimates a new simulator from every recording
    so far. Stops after ``passes`` passes, or earlier where an early stop is configured.

    Args:
        problem: the configuration resolved on its robot (`Problem.build`).
        engine: the rollout engine.
        target: the target; one trial per pass.
        progress: called after every generation of either phase.
        start: the state to continue from (a resumed run); None starts afresh.
    """
    config, space = problem.config, problem.space
    seed = config.run.seed
    state = start or CycleState()

    def reporter(
        p: int, phase: str, generations: int, unit: str = "generation"
    ) -> Callable[[int, float], None]:
        def report(generation: int, best: float) -> None:
            if progress is not None:
                progress(Progress(p, phase, generation, generations, best, unit))

        return report

    est = config.estimation
    sparse = int(est.optimizer == "multistart_sparse")  # one more stage: its candidate
    ga = est.optimizer == "ga"
    stages = (est.generations, "generation") if ga else (STAGES + sparse, "stage")
    lag_sensors = tuple(q.name for q in space.parameters if q.integer)

    for p in range(state.passes_done + 1, config.run.passes + 1):
        if state.finished:
            return
        trusted = trusts(problem, state)
        here = augmented(problem, state.added)  # with what was found missing, if any
        diagnosis = state_diagnosis(here, engine, state)  # after a change: what broke
        fit = with_stuck(here, diagnosis)  # a stuck sensor: simulated stuck from now on
        where = damaged_exploration(fit, diagnosis, state) or (
            fit,
            state.best_estimate,
            state.top_estimates,
            state.spreads,
        )
        hedged = config.exploration.hedge != "off" and state.misfits > 0
        source = choose_source(state.sources, hedged)
        report = reporter(p, "exploration", config.exploration.generations)
        if source == "estimate":
            seeded = diagnosis is not None or config.exploration.start == "champion"
            start_from = recovery_seeds(state, seeded)
            explored = explore_pass(
                where[0], engine, p, *where[1:], report, plain=trusted, seeds=start_from
            )
        else:  # the hedge: the unchanged model or the prior, as the trials chose
            explored = explore_source(problem, engine, p, source, report)
        controller = explored.controller
        recording = target.trial(controller, config.exploration.steps)
        retests: tuple[Recording, ...] = ()
        far, far_pass = state.best_target_distance, state.best_pass
        if config.trial.retests > 0 and worth_retesting(far, far_pass, recording.walked):
            steps = config.exploration.steps
            retests = tuple(target.trial(controller, steps) for _ in range(config.trial.retests))
        check = check_change(config, state, target, 1 + len(retests))
        every = (*state.recordings, recording, *retests, *_one(check.retest))
        recordings = fitted(every, check.since, check.skipped)
        mean, sd = spread([r.walked for r in (recording, *retests)])  # a fall: no champion
        far, far_pass, best_sd, best_trials = check.champion
        best, best_pass = champion(far, far_pass, mean, p)
        champion_trial = check.champion_trial
        if best_pass == p:
            best_sd, best_trials = sd, 1 + len(retests)
            champion_trial = len(state.recordings) + 1 + len(retests)
        estimated = estimate(
            fit,
            engine,
            recordings,
            pass_rng(seed, p, ESTIMATION),
            state.best_estimate,
            reporter(p, "estimation", *stages),
            state.estimation_population,
        )
        estimated, added = refined(
            problem, engine, recordings, estimated, state.added, pass_rng(seed, p, ESTIMATION, 1),
            reporter(p, "estimation", *stages),
        )  # fmt: skip
        if added != state.added:  # refined: the model with the new values written in
            here = augmented(problem, added)
            fit = with_stuck(here, diagnosis)
        repeat = repeat_fitness(problem, [recording, *retests])
        repeats = _repeat(state, repeat)  # this pass's value counted in
        target_repeat = mean_of(float(repeats["repeat_sum"]), int(repeats["repeat_passes"]))
        before = -np.inf if check.found else state.best_fitness
        consistent = config.estimation.uncertainty_tolerance
        status = estimate_status(space, estimated, before, consistent, repeat=target_repeat)
        searches: tuple[float, ...] = ()
        if config.estimation.misfit_check == "restarts":
            checked = check_misfit(
                fit, engine, recordings, estimated, status, before, target_repeat, p,
                reporter(p, "misfit check", RESTARTS, "restart"),
            )  # fmt: skip
            estimated, status, searches = checked.estimation, checked.status, checked.searches
            seeds = (seed, p)
            added = missing_after(
                problem, engine, status, estimated.genome, recordings, added, seeds
            )
        decoded = space.decode(estimated.genome)[0]
        spreads, spread_evaluations = estimate_spreads(fit, engine, recordings, estimated.genome)
        change_at, before_change, diagnosis = after_change(here, engine, state, check, every)
        record = PassRecord(
            index=p,
            controller=controller,
            exploration=explored.search,
            simulator=explored.simulator,
            sim=explored.sim,
            recording=recording,
            estimation=estimated,
            parameters=decoded,
            names=space.names,
            integer=space.is_lag,
            target_trials=target.trials,
            predicted_distance=explored.predicted,
            predicted_sd=explored.predicted_sd,
            top_estimates=top_estimates(problem, estimated),
            spreads=spreads,
            spread_evaluations=spread_evaluations,
            best_target_distance=best,
            best_pass=best_pass,
            estimate_status=status,
            retests=retests,
            best_target_sd=best_sd,
            best_target_trials=best_trials,
            repeat_fitness=repeat,
            trusted=trusted,
            lag_sensors=lag_sensors,
            change_retest=check.retest,
            change_score=check.score,
            change_detected=check.found,
            change_since=check.since,
            change_skipped=check.skipped,
            change_noise=check.noise,
            champion_trial=champion_trial,
            change_at=change_at,
            before_change=before_change,
            change_diagnosis=diagnosis,
            misfit_searches=searches,
            added=added,
            explored_from=source,
        )
        state = _next_state(config, state, record)
        yield record, state
