"""Hidden targets nobody tuned for: drawn at random from the estimation prior, and scored.

An estimator is judged on targets it has never seen. `draw_targets` draws N hidden
robots uniformly from the estimation's prior (every gene uniform in [-1, 1], decoded: the
paper's masses +0..3 kg and lags 0..20 steps, or any robot's declared unknowns), seeded.
Each is run against by the cycle (an ordinary run directory, resumable), and the run's
recorded trials are then re-estimated chained by each optimizer (`chain_scores`: passes
1..N in turn, each from its own previous result, as a run with that optimizer would have
estimated from the same trials). `summary` turns the scores into the benchmark's table:
the distribution of the mass error after given numbers of trials, lags exact, continuous
unknowns within a share of their range, the share of passes trapped (estimation fitness
more than `TRAP_TOLERANCE` below the truth's on the same recordings) and seconds per pass.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from eea.config.sections import DRIVES, GUIDES
from eea.cycle.estimation import STATUS_TOLERANCE, estimate
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.cycle.trial import Recording
from eea.rollout import Engine
from eea.runs.checkpoint import read_checkpoint
from eea.runs.ledger import Ledger
from eea.runs.runner import TargetChoice, read_run, resume_run, start_run
from eea.runs.store import trials_through
from eea.runs.targets import TargetSpec, read_truth
from eea.search.base import ESTIMATION, pass_rng
from eea.study.offline import offline_config

TRAP_TOLERANCE = 1e-3
"""A pass is trapped where its estimate scores this far or more below the truth."""
MASS_GOAL = 0.05
"""A run's mean mass error (kg) counts as found within this (``within`` of `summary`)."""


def target_from_values(problem: Problem, values: np.ndarray, name: str) -> TargetSpec:
    """A hidden target whose unknowns have the given decoded values.

    Args:
        problem: the configuration resolved on its robot (its space names the unknowns).
        values: (p,) one value per unknown, in the estimation's units (kg added, steps,
            absolute frictions, gain factors, ...).
        name: the target's name (recorded in run.json).

    Returns:
        The target, its values as ``[[target.parameters]]``.
    """
    space = problem.space
    parameters = tuple(
        (p.kind, p.name, float(int(v)) if p.integer else float(v))
        for p, v in zip(space.parameters, np.asarray(values, dtype=np.float64))
    )
    return TargetSpec(name, None, None, parameters)


def draw_targets(problem: Problem, n: int, seed: int) -> list[TargetSpec]:
    """``n`` hidden targets drawn uniformly from the estimation prior.

    Target k's genes come from ``SeedSequence(seed, spawn_key=(k,))``, so target k is the
    same whatever ``n``.

    Returns:
        Targets named ``random_{seed}_{k:03d}``.
    """
    space = problem.space
    out = []
    for k in range(n):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
        values = space.decode(rng.uniform(-1.0, 1.0, space.n_genes))[0]
        out.append(target_from_values(problem, values, f"random_{seed}_{k:03d}"))
    return out


SPARSE_CHANGED = (1, 3)
"""How many unknowns a sparse target changes: 1 to 3, drawn (the rest keep their defaults)."""


def draw_sparse_targets(problem: Problem, n: int, seed: int) -> list[TargetSpec]:
    """``n`` hidden targets that differ from the robot's model in 1 to 3 unknowns.

    A real robot's model is mostly right: most masses are, one payload is not. Target k
    draws, from ``SeedSequence(seed, spawn_key=(k,))``, how many unknowns it changes
    (`SPARSE_CHANGED`), which (without repeats) and their values (uniform over each
    range); every other unknown keeps the unchanged model's value (no mass added, no lag,
    the file's friction, a gain factor of 1, ...), which must lie in its range.

    Returns:
        Targets named ``sparse_{seed}_{k:03d}``, target k the same whatever ``n``.

    Raises:
        ValueError: where an unknown's unchanged value lies outside its range.
    """
    space = problem.space
    defaults = _unchanged(problem)
    low, high = SPARSE_CHANGED
    out = []
    for k in range(n):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
        count = int(rng.integers(low, min(high, space.n_genes) + 1))
        which = rng.choice(space.n_genes, size=count, replace=False)
        drawn = space.decode(rng.uniform(-1.0, 1.0, space.n_genes))[0]
        values = defaults.copy()
        values[which] = drawn[which]
        out.append(target_from_values(problem, values, f"sparse_{seed}_{k:03d}"))
    return out


def _unchanged(problem: Problem) -> np.ndarray:
    """(p,) each unknown's value in the unchanged model, in the estimation's units."""
    space = problem.space
    values = np.zeros(space.n_genes) if space.model_values is None else space.model_values
    for p, value in zip(space.parameters, values):
        if not p.low <= value <= p.high:
            raise ValueError(
                f"{p.kind} of {p.name!r}: the model's value {value:g} lies outside its "
                f"range [{p.low:g}, {p.high:g}], so no target can keep it"
            )
    return values.copy()


def record_run(out: Path, problem: Problem, spec: TargetSpec, engine: Engine) -> Path:
    """The cycle against ``spec`` in run directory ``out``: run, resumed, or left as done.

    A finished run with fewer passes than ``problem`` asks for is extended
    (`eea.runs.runner.resume_run`'s ``passes``); one with more, or one that stopped early
    (``[run] transfer_tolerance`` or ``stall_passes``), is left as it is, as a replication
    leaves it.

    Returns:
        ``out``, holding at least ``problem.config.run.passes`` finished passes, or fewer
        where it stopped early.
    """
    passes = problem.config.run.passes
    if (out / "checkpoint.json").exists():
        checkpoint = read_checkpoint(out)
        if checkpoint["passes_done"] < passes and not checkpoint["finished"]:
            resume_run(out, lambda name, threads: engine, passes=passes)
    else:
        if out.exists():  # stopped before its first checkpoint: nothing was made
            for p in sorted(out.rglob("*"), reverse=True):
                p.unlink() if p.is_file() else p.rmdir()
            out.rmdir()
        start_run(str(out), problem.config, TargetChoice(spec=spec), engine)
    return out


def chain_scores(
    run: Path,
    engine: Engine,
    optimizer: str,
    passes: int | None = None,
    config_path: str | None = None,
) -> dict[str, Any]:
    """Re-estimate a run's trials chained with ``optimizer`` and score every pass.

    Pass q sees trials 1..q, starts from this search's own estimate of pass q - 1 and draws
    from the run's pass-q estimation generator (as a run with that optimizer would).

    Args:
        run: a finished run directory with a truth (a simulated target).
        engine: the engine.
        optimizer: the estimation's ``[estimation] optimizer``, then ``+VALUE`` for each
            ``drive`` or ``guide`` other than the run's (``multistart+replay+continuous``).
        passes: passes to re-estimate (default: all the run has).
        config_path: a TOML file laid over the run's configuration.

    Returns:
        Plain values: ``passes`` (per pass: ``fitness``, ``truth_fitness``, ``errors``
        per parameter, ``mean_mass_error``, ``lags_exact``, ``max_relative_error`` of the
        continuous unknowns as a share of their range; with a drive other than the closed
        loop also ``closed_loop_fitness`` and ``closed_loop_truth_fitness``, the estimate
        and the truth scored by the paper's closed-loop fitness), ``seconds`` (the
        searches only) and ``evaluations`` (of the last pass).
    """
    run_config, _, doc = read_run(run)
    name, *settings = optimizer.split("+")
    config = offline_config(run_config, config_path, name)
    for value in settings:
        if value in DRIVES:
            config = config.replace("estimation", drive=value)
        elif value in GUIDES:
            config = config.replace("estimation", guide=value)
        else:
            raise ValueError(f"{optimizer}: {value!r} is neither a drive nor a guide")
    closed = (
        Problem.build(config.replace("estimation", drive="closed_loop"))
        if config.estimation.drive != "closed_loop"
        else None
    )
    problem = Problem.build(config)
    space = problem.space
    truth_spec = read_truth(run)
    if truth_spec is None:
        raise ValueError(f"{run} has no truth.toml: only simulated targets can be scored")
    truth = truth_spec.truth(problem.robot, space)
    true_genome = space.encode(truth)
    n = int(doc["passes_done"]) if passes is None else passes
    ledger = Ledger(run)
    spent = [trials_through(run, q) for q in range(n + 1)]  # trials by the end of pass q
    recordings: list[Recording] = [ledger.read(i)[0] for i in range(1, spent[n] + 1)]
    span = np.where(space.high > space.low, space.high - space.low, 1.0)
    seed = config.run.seed
    start, carried = None, None
    seconds, rows, evaluations = 0.0, [], 0
    for q in range(1, n + 1):
        t0 = time.perf_counter()
        found = estimate(
            problem,
            engine,
            recordings[: spent[q]],
            pass_rng(seed, q, ESTIMATION),
            start,
            carried=carried,
        )
        seconds += time.perf_counter() - t0
        start, carried, evaluations = found.genome, found.population, found.evaluations
        truth_fitness = float(
            estimation_fitness(problem, engine, recordings[: spent[q]])(true_genome)[0][0]
        )
        err = np.abs(space.decode(found.genome)[0] - truth)
        row: dict[str, Any] = {
            "pass": q,
            "fitness": found.fitness,
            "truth_fitness": truth_fitness,
            "errors": {name: float(e) for name, e in zip(space.names, err)},
            "lags_exact": bool((err[space.is_lag] == 0).all()),
        }
        if space.is_mass.any():
            row["mean_mass_error"] = float(err[space.is_mass].mean())
        cont = ~space.is_lag
        if cont.any():
            row["max_relative_error"] = float((err[cont] / span[cont]).max())
        if closed is not None:
            paper = estimation_fitness(closed, engine, recordings[: spent[q]])
            both = paper(np.vstack([found.genome[None], true_genome]))[0]
            row["closed_loop_fitness"], row["closed_loop_truth_fitness"] = map(float, both)
        rows.append(row)
    return {"passes": rows, "seconds": seconds, "evaluations": evaluations, "optimizer": optimizer}


def trapped(row: dict[str, Any], closed_loop: bool = False) -> bool:
    """Whether a pass's estimate scores more than `TRAP_TOLERANCE` below the truth's.

    With ``closed_loop``, both as the paper's closed-loop fitness scores them (where the
    search used another drive; otherwise its own fitness).
    """
    if closed_loop and "closed_loop_fitness" in row:
        return row["closed_loop_fitness"] < row["closed_loop_truth_fitness"] - TRAP_TOLERANCE
    return row["fitness"] < row["truth_fitness"] - TRAP_TOLERANCE


def misfits(rows: list[dict[str, Any]]) -> list[bool]:
    """Per chained pass, whether a run would call its estimate a ``misfit``.

    As `eea.cycle.estimation.estimate_status` on a noise-free target: its fitness more than
    `STATUS_TOLERANCE` below the best an earlier pass's estimate had on its own trials.
    """
    best, out = -np.inf, []
    for r in rows:
        out.append(bool(np.isfinite(best) and r["fitness"] < best - STATUS_TOLERANCE))
        best = max(best, r["fitness"])
    return out


def summary(
    scores: list[dict[str, Any]],
    trials: tuple[int, ...] = (3, 5, 10),
    trap_from: int = 5,
    relative_share: float = 0.05,
) -> dict[str, Any]:
    """The benchmark's figures over runs scored by one optimizer.

    Args:
        scores: `chain_scores` results (one per run).
        trials: the numbers of trials after which the errors are reported.
        trap_from: trapped passes are counted from this pass on.
        relative_share: a continuous unknown is "close" within this share of its range.

    Returns:
        ``runs``; per trial count ``t`` (as a string): the mean mass error's ``median``,
        ``p90`` and ``worst`` (kg) over runs, ``within`` (share of runs at most
        `MASS_GOAL` off), ``lags_exact`` (share of runs),
        ``close`` (share of runs with every continuous unknown within ``relative_share`` of
        its range); ``trapped_runs`` (share of runs with a trapped pass from ``trap_from``
        on), ``trapped_passes`` (share of those passes), the same two by the closed-loop
        fitness (``trapped_runs_closed_loop``, ``trapped_passes_closed_loop``: where the
        search's own fitness is another drive's), ``misfit_runs`` (share of runs with a
        pass the run would have called ``misfit``, `misfits`) and ``seconds_per_pass``.
    """
    out: dict[str, Any] = {"runs": len(scores)}
    for t in trials:
        rows = [s["passes"][t - 1] for s in scores if len(s["passes"]) >= t]
        if not rows:
            continue
        cell: dict[str, float] = {
            "lags_exact": float(np.mean([r["lags_exact"] for r in rows])),
        }
        if "mean_mass_error" in rows[0]:
            mass = np.array([r["mean_mass_error"] for r in rows])
            cell |= {
                "median": float(np.median(mass)),
                "p90": float(np.quantile(mass, 0.9)),
                "worst": float(mass.max()),
                "within": float(np.mean(mass <= MASS_GOAL)),
            }
        if "max_relative_error" in rows[0]:
            rel = np.array([r["max_relative_error"] for r in rows])
            cell["close"] = float(np.mean(rel <= relative_share))
        out[str(t)] = cell
    for suffix, closed_loop in (("", False), ("_closed_loop", True)):
        late = [[trapped(r, closed_loop) for r in s["passes"][trap_from - 1 :]] for s in scores]
        late = [x for x in late if x]
        runs = float(np.mean([any(x) for x in late])) if late else 0.0
        out[f"trapped_runs{suffix}"] = runs
        out[f"trapped_passes{suffix}"] = (
            float(np.mean([v for x in late for v in x])) if late else 0.0
        )
    out["misfit_runs"] = float(np.mean([any(misfits(s["passes"])) for s in scores]))
    npass = sum(len(s["passes"]) for s in scores)
    out["seconds_per_pass"] = sum(s["seconds"] for s in scores) / max(npass, 1)
    return out
