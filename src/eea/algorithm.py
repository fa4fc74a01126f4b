"""The estimation-exploration algorithm (SPEC §5, §7, §8): two searches and the cycle.

No I/O here: the cycle yields one `PassRecord` per pass and reports progress through an
optional callback; the caller decides what to store and show.

Randomness: pass p's exploration, estimation, exploration ensemble and prediction
ensemble each draw from their own generator, ``SeedSequence(seed, spawn_key=(p, phase))``,
so results depend on the seed only (not on threads, batch sizes or how many passes were
asked for), and the paper's plain exploration draws exactly what it drew before
ensembles existed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from eea.cmaes_search import cmaes_budget, cmaes_search
from eea.config import Config
from eea.controller import N_WEIGHTS
from eea.ensemble import EnsembleSpec, aggregate, member_source
from eea.ga import GeneticAlgorithm
from eea.metrics import forward_distance, rolling_mean_fitness
from eea.robot import N_BODIES, N_SENSORS, Robot
from eea.rollout import Engine, RolloutResult
from eea.simparams import N_GENES, SimParams
from eea.target import Recording, Target
from eea.trial_choice import disagreement, pick
from eea.uncertainty import parameter_spreads

EXPLORATION, ESTIMATION, ENSEMBLE, PREDICTION = 0, 1, 2, 3
TOP_ESTIMATES = 10
"""Best distinct estimation genomes kept after each pass (at least K of an ensemble)."""


@dataclass(frozen=True)
class Progress:
    """One generation done (for progress displays).

    Attributes:
        pass_index: the pass, from 1.
        phase: ``"exploration"`` or ``"estimation"``.
        generation: the generation just evaluated, from 1.
        generations: generations in the phase.
        best_fitness: the best fitness so far in the phase.
    """

    pass_index: int
    phase: str
    generation: int
    generations: int
    best_fitness: float


ProgressFn = Callable[[Progress], None]


@dataclass(frozen=True)
class SearchResult:
    """The outcome of one GA pass.

    Attributes:
        genome: the best genome.
        fitness: its fitness.
        evaluations: genomes evaluated.
        rollouts: rollouts run (estimation runs one per tried controller per genome).
        unstable: evaluations whose physics went unstable (given the worst fitness).
        population: (pop, n_genes) the final population, best first.
        population_fitness: (pop,) its fitness.
    """

    genome: np.ndarray
    fitness: float
    evaluations: int
    rollouts: int
    unstable: int
    population: np.ndarray
    population_fitness: np.ndarray


def pass_rng(seed: int, pass_index: int, phase: int) -> np.random.Generator:
    """The generator of one phase of one pass."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(pass_index, phase)))


def _search(
    ga: GeneticAlgorithm,
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    rollouts_per_eval: int,
    report: Callable[[int, float], None],
) -> SearchResult:
    unstable = 0
    while not ga.done:
        genomes = ga.ask()
        fitness, bad = evaluate(genomes)
        unstable += int(bad.sum())
        record = ga.tell(np.where(bad, -np.inf, fitness))
        report(record.generation, record.best_fitness)
    return SearchResult(
        ga.best_genome,
        ga.best_fitness,
        ga.evaluations,
        ga.evaluations * rollouts_per_eval,
        unstable,
        ga.genomes.copy(),
        ga.fitness.copy(),
    )


def distinct_best(keys: np.ndarray, m: int) -> np.ndarray:
    """Indices of the first ``m`` rows whose keys differ from every earlier kept row.

    Args:
        keys: (n, q) one key per genome, best genome first.
        m: how many to keep at most.

    Returns:
        (<= m,) indices in rank order.
    """
    kept: list[int] = []
    seen: set[bytes] = set()
    for i, row in enumerate(np.ascontiguousarray(keys)):
        key = row.tobytes()
        if key not in seen:
            seen.add(key)
            kept.append(i)
            if len(kept) == m:
                break
    return np.array(kept, dtype=np.intp)


def top_estimates(config: Config, result: SearchResult) -> np.ndarray:
    """The best distinct genomes of an estimation's final population, best first.

    Two genomes count as distinct where their decoded simulators differ (masses to
    1e-3 kg, or any lag).

    Returns:
        (m, 17) genomes, m <= max(TOP_ESTIMATES, ensemble).
    """
    space = config.estimation.space
    increases, lags = space.decode(result.population)
    keys = np.concatenate([np.rint(increases * 1000), lags], axis=1).astype(np.int64)
    m = max(TOP_ESTIMATES, config.exploration.ensemble)
    return result.population[distinct_best(keys, m)]


def ensemble_spec(config: Config, robot: Robot) -> EnsembleSpec:
    """The exploration ensemble the configuration describes."""
    exp, est = config.exploration, config.estimation
    return EnsembleSpec(
        size=exp.ensemble,
        source=exp.ensemble_source,
        mass_sd=exp.ensemble_mass_sd,
        lag_jitter=exp.ensemble_lag_jitter,
        low_masses=robot.default_masses,
        high_masses=robot.default_masses + est.max_mass_increase,
        max_lag=est.max_lag,
    )


Members = Callable[[], SimParams]
"""Gives the K simulators of an ensemble for the next generation (`eea.ensemble`)."""


def explore(
    config: Config,
    robot: Robot,
    engine: Engine,
    simulator: SimParams,
    rng: np.random.Generator,
    report: Callable[[int, float], None] = lambda g, f: None,
    members: Members | None = None,
) -> SearchResult:
    """Evolve a controller that walks far in one simulator or an ensemble (SPEC §5).

    With an ensemble, each generation's genomes are run in all K members in one batched
    engine call (genome-major: genome i's K rollouts are contiguous) and the K distances
    are aggregated as ``[exploration] aggregate`` says; a genome whose rollout went
    unstable in any member gets the worst fitness.

    Args:
        config: the configuration.
        robot: the robot.
        engine: the rollout engine.
        simulator: the simulator to explore in, batch 1 (used where ``members`` is None).
        rng: the phase's generator.
        report: called with (generation, best fitness) after each generation.
        members: gives the ensemble for each generation; None: ``simulator`` alone.

    Returns:
        The best controller genome (68,) and its fitness (m): its forward distance in the
        simulator, or its aggregate over the ensemble.
    """
    exp = config.exploration
    ga = GeneticAlgorithm(config.ga, N_WEIGHTS, exp.population, exp.generations, rng)
    draw = members if members is not None else (lambda: simulator)
    k = exp.ensemble if members is not None else 1

    def evaluate(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sims = draw()
        n = len(genomes)
        result = engine.rollout(robot, sims.tile(n), np.repeat(genomes, k, axis=0), exp.steps)
        if k == 1:
            return forward_distance(result.com), result.unstable
        distance = forward_distance(result.com).reshape(n, k)
        score = aggregate(distance, exp.aggregate, exp.aggregate_weight, exp.cvar_fraction)
        return score, result.unstable.reshape(n, k).any(axis=1)

    return _search(ga, evaluate, k, report)


def predict(
    config: Config, robot: Robot, engine: Engine, controller: np.ndarray, members: Members
) -> tuple[float, float]:
    """The ensemble's prediction of a controller's distance: mean and SD (ddof 0), m.

    Args:
        config: the configuration.
        robot: the robot.
        engine: the rollout engine.
        controller: (68,) the controller.
        members: gives the K simulators to predict with: a fresh draw from its own
            generator for a noisy ensemble, not the draws the controller was selected on
            (a noiseless ``estimation`` ensemble has only its fixed members).
    """
    sims = members()
    result = engine.rollout(
        robot, sims, np.repeat(controller[None], len(sims), axis=0), config.exploration.steps
    )
    d = forward_distance(result.com)
    return float(d.mean()), float(d.std())


def estimation_fitness(
    config: Config, robot: Robot, engine: Engine, recordings: list[Recording]
) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The estimation's fitness: (k, 17) genomes -> ((k,) fitness, (k,) unstable).

    Each candidate runs every tried controller for ``header`` steps in one batched call,
    and its delivered sensors are scored against the recordings by the rolling mean
    metric (SPEC §7).
    """
    est = config.estimation
    space = est.space
    controllers = np.stack([r.controller for r in recordings])  # (c, 68)
    actual = np.stack([r.sensors[: est.header] for r in recordings])  # (c, h, 8)
    c = len(recordings)

    def evaluate(genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = len(genomes)
        params = space.simulators(robot, genomes).repeat(c)  # candidate-major: (k * c)
        result = engine.rollout(robot, params, np.tile(controllers, (k, 1)), est.header)
        observed = result.sensors.reshape(k, c, est.header, -1)
        fitness = rolling_mean_fitness(actual, observed, est.header, est.window)
        return fitness, result.unstable.reshape(k, c).any(axis=1)

    return evaluate


def estimate_spreads(
    config: Config,
    robot: Robot,
    engine: Engine,
    recordings: list[Recording],
    genome: np.ndarray,
) -> tuple[np.ndarray, int]:
    """Each parameter's spread around an estimate (`eea.uncertainty`): (17,), evaluations."""
    est = config.estimation
    return parameter_spreads(
        estimation_fitness(config, robot, engine, recordings),
        genome,
        N_BODIES,
        est.max_mass_increase,
        est.max_lag,
        est.uncertainty_tolerance,
    )


def estimate(
    config: Config,
    robot: Robot,
    engine: Engine,
    recordings: list[Recording],
    rng: np.random.Generator,
    seed_genome: np.ndarray | None = None,
    report: Callable[[int, float], None] = lambda g, f: None,
    carried: np.ndarray | None = None,
) -> SearchResult:
    """Search simulator modifications that reproduce every recording (SPEC §7).

    Each candidate runs every tried controller for only ``header`` steps: nothing later
    enters the rolling mean metric. ``[estimation] optimizer`` picks the search, each with
    the same evaluation budget: ``ga`` (the paper: random genomes plus one copy of the
    previous best), ``ga_carry`` (the paper's GA starting from the previous pass's whole
    final population) or ``cmaes`` (`eea.cmaes_search`, from the previous best).

    Args:
        config: the configuration.
        robot: the robot.
        engine: the rollout engine.
        recordings: the target trials so far (c of them).
        rng: the phase's generator.
        seed_genome: (17,) the previous pass's best, placed once in the initial population.
        report: called with (generation, best fitness) after each generation.
        carried: (pop, 17) the previous pass's final population (``ga_carry``), or None.

    Returns:
        The best estimation genome (17,) and its rolling mean fitness.
    """
    est = config.estimation
    c = len(recordings)
    evaluate = estimation_fitness(config, robot, engine, recordings)
    if est.optimizer == "cmaes":
        lam, generations = cmaes_budget(config.ga, est.population, est.generations)
        genomes, fitness, evaluations, unstable = cmaes_search(
            evaluate,
            N_BODIES,
            N_SENSORS,
            est.max_lag,
            lam,
            generations,
            est.population,
            rng,
            seed_genome,
            report,
        )
        return SearchResult(
            genomes[0].copy(),
            float(fitness[0]),
            evaluations,
            evaluations * c,
            unstable,
            genomes,
            fitness,
        )
    seeds = carried if est.optimizer == "ga_carry" and carried is not None else seed_genome
    ga = GeneticAlgorithm(config.ga, N_GENES, est.population, est.generations, rng, seeds=seeds)
    return _search(ga, evaluate, c, report)


@dataclass(frozen=True)
class PassRecord:
    """Everything one pass produced (SPEC §8).

    Attributes:
        index: the pass, from 1.
        controller: (68,) C_i, the controller tried on the target (the exploration's best
            unless ``[exploration] trial_choice`` says otherwise).
        exploration: that search's outcome (fitness: simulated distance in the GA).
        simulator: the simulator the exploration used (batch 1).
        sim: the rollout of C_i in that simulator (its "simulated twin").
        recording: the target trial of C_i.
        estimation: this pass's estimation outcome (genome: the new best estimate).
        increases: (9,) decoded mass increases of the estimate (kg).
        lags: (8,) decoded lags of the estimate (steps).
        target_trials: target trials spent so far.
        predicted_distance: the exploration ensemble's mean distance of C_i over a fresh
            draw of K members (m); the simulated distance when K = 1.
        predicted_sd: their SD (m); 0 when K = 1.
        top_estimates: (m, 17) the estimation's best distinct genomes, best first.
        trial_rank: the rank of C_i in the exploration's final population (0: the best;
            other trial choices may try another, `eea.trial_choice`).
        spreads: (17,) each parameter's spread around the estimate (kg, steps), from a
            profile of the estimation fitness (`eea.uncertainty`).
        spread_evaluations: candidates that profile evaluated.
    """

    index: int
    controller: np.ndarray
    exploration: SearchResult
    simulator: SimParams
    sim: RolloutResult
    recording: Recording
    estimation: SearchResult
    increases: np.ndarray
    lags: np.ndarray
    target_trials: int
    predicted_distance: float
    predicted_sd: float
    top_estimates: np.ndarray
    trial_rank: int = 0
    spreads: np.ndarray | None = None
    spread_evaluations: int = 0

    @property
    def sim_distance(self) -> float:
        """Forward distance of C_i in the simulator it was evolved in (m)."""
        return float(forward_distance(self.sim.com[0]))

    @property
    def target_distance(self) -> float:
        """Forward distance of C_i on the target (m)."""
        return self.recording.distance


@dataclass(frozen=True)
class CycleState:
    """Where the cycle stands between two passes: everything it needs to go on.

    The random generators need no state of their own: pass p's are derived from the seed
    and p (`pass_rng`), so a cycle resumed at pass p draws exactly what it would have.

    Attributes:
        passes_done: passes finished.
        recordings: the target trials of those passes, in order.
        best_estimate: (17,) the last pass's best estimation genome, or None before pass 1.
        top_estimates: (m, 17) the last estimation's best distinct genomes (the first is
            ``best_estimate``), or None before pass 1.
        estimation_population: (pop, 17) the last estimation's final population, best
            first (``ga_carry`` starts from it), or None before pass 1.
        best_fitness: the best estimation fitness so far (for the stall criterion).
        stalled: passes since the estimation fitness last improved.
        finished: whether an early-stop criterion ended the cycle.
    """

    passes_done: int = 0
    recordings: tuple[Recording, ...] = ()
    best_estimate: np.ndarray | None = None
    top_estimates: np.ndarray | None = None
    estimation_population: np.ndarray | None = None
    best_fitness: float = -np.inf
    stalled: int = 0
    finished: bool = False


def _next_state(config: Config, state: CycleState, record: PassRecord) -> CycleState:
    fitness = record.estimation.fitness
    stalled = state.stalled + 1 if fitness <= state.best_fitness else 0
    tol = config.run.transfer_tolerance
    gap = abs(record.target_distance - record.sim_distance)
    transferred = tol > 0 and gap <= tol * abs(record.sim_distance)
    stall = config.run.stall_passes
    return CycleState(
        passes_done=record.index,
        recordings=(*state.recordings, record.recording),
        best_estimate=record.estimation.genome,
        top_estimates=record.top_estimates,
        estimation_population=record.estimation.population,
        best_fitness=max(state.best_fitness, fitness),
        stalled=stalled,
        finished=transferred or (stall > 0 and stalled >= stall),
    )


def choose_trial(
    config: Config,
    robot: Robot,
    engine: Engine,
    explored: SearchResult,
    candidates: SimParams | None,
) -> int:
    """The rank, in the exploration's final population, of the controller to try.

    Args:
        config: the configuration (``[exploration] trial_choice``).
        robot: the robot.
        engine: the engine.
        explored: the exploration's outcome (population best first).
        candidates: the last estimation's best distinct simulators, or None in pass 1.

    Returns:
        0 for the best (always with ``best``, and before the first estimation).
    """
    exp = config.exploration
    if exp.trial_choice == "best" or candidates is None:
        return 0
    models = SimParams(
        candidates.masses[: exp.disagreement_models], candidates.lags[: exp.disagreement_models]
    )
    n, k, h = len(explored.population), len(models), config.estimation.header
    result = engine.rollout(robot, models.tile(n), np.repeat(explored.population, k, 0), h)
    series = result.sensors.reshape(n, k, h, -1)
    spread = np.where(result.unstable.reshape(n, k).any(axis=1), -np.inf, disagreement(series))
    return pick(exp.trial_choice, explored.population_fitness, spread)


def _members(
    spec: EnsembleSpec,
    simulator: SimParams,
    candidates: SimParams | None,
    rng: np.random.Generator,
) -> Members | None:
    """The ensemble's member source, or None for the paper's single simulator."""
    return None if spec.size == 1 else member_source(spec, simulator, candidates, rng)


def run_cycle(
    config: Config,
    robot: Robot,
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
        config: the configuration.
        robot: the robot.
        engine: the rollout engine.
        target: the target; one trial per pass.
        progress: called after every generation of either phase.
        start: the state to continue from (a resumed run); None starts afresh.
    """
    seed = config.run.seed
    space = config.estimation.space
    state = start or CycleState()
    spec = ensemble_spec(config, robot)

    def reporter(p: int, phase: str, generations: int) -> Callable[[int, float], None]:
        def report(generation: int, best: float) -> None:
            if progress is not None:
                progress(Progress(p, phase, generation, generations, best))

        return report

    for p in range(state.passes_done + 1, config.run.passes + 1):
        if state.finished:
            return
        if state.best_estimate is None:
            simulator = SimParams.default(robot)
        else:
            simulator = space.simulators(robot, state.best_estimate)
        candidates = None
        if state.top_estimates is not None:
            candidates = space.simulators(robot, state.top_estimates)

        explored = explore(
            config,
            robot,
            engine,
            simulator,
            pass_rng(seed, p, EXPLORATION),
            reporter(p, "exploration", config.exploration.generations),
            _members(spec, simulator, candidates, pass_rng(seed, p, ENSEMBLE)),
        )
        rank = choose_trial(config, robot, engine, explored, candidates)
        controller = explored.population[rank]
        twin = engine.rollout(robot, simulator, controller[None], config.exploration.steps)
        if spec.size == 1:
            predicted = float(forward_distance(twin.com[0])), 0.0
        else:
            draw = member_source(spec, simulator, candidates, pass_rng(seed, p, PREDICTION))
            predicted = predict(config, robot, engine, controller, draw)
        recording = target.trial(controller, config.exploration.steps)
        estimated = estimate(
            config,
            robot,
            engine,
            [*state.recordings, recording],
            pass_rng(seed, p, ESTIMATION),
            state.best_estimate,
            reporter(p, "estimation", config.estimation.generations),
            state.estimation_population,
        )
        increases, lags = space.decode(estimated.genome)
        spreads, spread_evaluations = estimate_spreads(
            config, robot, engine, [*state.recordings, recording], estimated.genome
        )
        record = PassRecord(
            index=p,
            controller=controller,
            exploration=explored,
            simulator=simulator,
            sim=twin,
            recording=recording,
            estimation=estimated,
            increases=increases[0],
            lags=lags[0],
            target_trials=target.trials,
            predicted_distance=predicted[0],
            predicted_sd=predicted[1],
            top_estimates=top_estimates(config, estimated),
            trial_rank=rank,
            spreads=spreads,
            spread_evaluations=spread_evaluations,
        )
        state = _next_state(config, state, record)
        yield record, state
