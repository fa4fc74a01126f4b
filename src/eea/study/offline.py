"""``eea estimate RUN_DIR``: the estimation re-run offline on a run's recorded trials.

The benchmark every estimation change is compared on: the same recordings (the run's
ledger, no new target trial), the same budget, another optimizer or setting. With the
run's own configuration, seed and engine it reproduces the run's estimate of that pass bit
for bit: pass N's estimation draws from ``SeedSequence(seed, (N, 1))``, starts from pass
N - 1's estimate and final population and sees trials 1..N.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eea.config import Config, from_dict, overlay_file, to_dict
from eea.cycle.estimation import estimate, estimate_spreads
from eea.cycle.problem import Problem
from eea.errors import ConfigError
from eea.rollout import Engine
from eea.runs.ledger import Ledger
from eea.runs.pinned import run_robot
from eea.runs.runner import read_run
from eea.runs.store import finished_pass, load_pass, trials_through
from eea.runs.targets import read_truth
from eea.search.base import ESTIMATION, pass_rng


@dataclass(frozen=True)
class OfflineEstimate:
    """What an offline estimation found.

    Attributes:
        pass_index: the pass whose recordings (1..pass) were used.
        optimizer: the search.
        seed: the seed of its generator.
        fitness: the best rolling mean fitness.
        parameters: name (as in passes.csv) -> decoded value.
        errors: name -> absolute error against truth.toml (empty without a truth).
        spreads: name -> the parameter's spread around the estimate (`eea.cycle.uncertainty`).
        mean_mass_error: mean absolute mass error (kg), or None without a truth.
        evaluations: candidates evaluated in the last pass's search.
        seconds: wall time of the search (all passes when chained).
        genome: (p,) the best genome.
        history: per pass searched (one, or 1..N chained): its fitness and, with a truth,
            its mass errors per body, mean mass error and mean lag error.
    """

    pass_index: int
    optimizer: str
    seed: int
    fitness: float
    parameters: dict[str, float]
    errors: dict[str, float]
    spreads: dict[str, float]
    mean_mass_error: float | None
    evaluations: int
    seconds: float
    genome: np.ndarray
    history: list[dict[str, Any]]

    def as_json(self) -> dict[str, Any]:
        """JSON-ready: every attribute but the genome, which becomes a list."""
        return {
            "pass": self.pass_index,
            "optimizer": self.optimizer,
            "seed": self.seed,
            "fitness": self.fitness,
            "parameters": self.parameters,
            "errors": self.errors,
            "spreads": self.spreads,
            "mean_mass_error": self.mean_mass_error,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "genome": [float(g) for g in self.genome],
            "history": self.history,
        }


def offline_config(run_config: Config, config_path: str | None, optimizer: str | None) -> Config:
    """The run's configuration with a file's sections and an optimizer laid over it."""
    raw = to_dict(run_config)
    if config_path is not None:
        raw = overlay_file(raw, config_path)
    if optimizer is not None:
        raw["estimation"]["optimizer"] = optimizer
    return from_dict(raw)


def estimate_offline(
    out: Path,
    engine: Engine,
    pass_index: int | None = None,
    config_path: str | None = None,
    optimizer: str | None = None,
    seed: int | None = None,
    chain: bool = False,
) -> OfflineEstimate:
    """Re-run pass ``pass_index``'s estimation of the run in ``out``.

    Alone, the pass starts from the run's own estimate of the pass before (as the run
    did). Chained, every pass 1..N is re-estimated in turn, each from the previous one's
    result: what a run with these estimation settings would have estimated from the same
    trials (an optimizer that carries its population shows its effect only so).

    Args:
        out: the run directory.
        engine: the engine (the run's own reproduces its estimate bit for bit).
        pass_index: the pass (default: the last finished).
        config_path: a TOML file laid over the run's configuration (e.g. [estimation]).
        optimizer: overrides ``[estimation] optimizer``.
        seed: the seed of the estimation's generator (default: the run's).
        chain: re-estimate passes 1..N in turn instead of pass N alone.

    Raises:
        RunDirError, ConfigError: for a directory, pass or configuration that cannot be used.
    """
    run_config, _, _ = read_run(out)
    config = offline_config(run_config, config_path, optimizer)
    p = finished_pass(out, pass_index)
    ledger = Ledger(out)
    spent = [trials_through(out, q) for q in range(p + 1)]  # trials by the end of pass q
    recordings = [ledger.read(i)[0] for i in range(1, spent[p] + 1)]
    header = config.estimation.header
    if any(len(r.sensors) < header for r in recordings):
        raise ConfigError(f"config [estimation] header {header} is longer than the recordings")
    problem = Problem.build(config, run_robot(out, run_config))
    robot, space = problem.robot, problem.space
    s = run_config.run.seed if seed is None else seed
    started = time.perf_counter()
    if chain:  # passes 1..p in turn, each from this search's own previous result
        first, start, carried = 1, None, None
    else:  # pass p alone, from the run's own estimate of pass p - 1
        previous = load_pass(out, p - 1) if p > 1 else {}
        first, start, carried = p, previous.get("estimate"), previous.get("estimation_population")
    truth = read_truth(out)
    true = None if truth is None else truth.truth(robot, space)
    history: list[dict[str, Any]] = []
    for q in range(first, p + 1):
        result = estimate(
            problem,
            engine,
            recordings[: spent[q]],
            pass_rng(s, q, ESTIMATION),
            start,
            carried=carried,
        )
        start, carried = result.genome, result.population
        step: dict[str, Any] = {"pass": q, "fitness": result.fitness}
        if true is not None:
            err = np.abs(space.decode(result.genome)[0] - true)
            step["errors"] = {n: float(e) for n, e in zip(space.names, err)}
            if space.is_mass.any():
                step["mass_errors"] = [float(e) for e in err[space.is_mass]]
                step["mean_mass_error"] = float(err[space.is_mass].mean())
            if space.is_lag.any():
                step["mean_lag_error"] = float(err[space.is_lag].mean())
        history.append(step)
    seconds = time.perf_counter() - started
    sd, _ = estimate_spreads(problem, engine, recordings, result.genome)
    spreads = {n: float(v) for n, v in zip(space.names, sd)}
    decoded = space.decode(result.genome)[0]
    parameters: dict[str, float | int] = {
        n: int(v) if lag else float(v) for n, v, lag in zip(space.names, decoded, space.is_lag)
    }
    errors: dict[str, float] = {}
    mean_mass_error = None
    if true is not None:
        errors = {n: abs(float(parameters[n]) - float(t)) for n, t in zip(space.names, true)}
        if space.is_mass.any():
            mean_mass_error = float(np.abs(decoded - true)[space.is_mass].mean())
    return OfflineEstimate(
        pass_index=p,
        optimizer=config.estimation.optimizer,
        seed=s,
        fitness=result.fitness,
        parameters=parameters,
        errors=errors,
        spreads=spreads,
        mean_mass_error=mean_mass_error,
        evaluations=result.evaluations,
        seconds=seconds,
        genome=result.genome,
        history=history,
    )


def format_estimate(e: OfflineEstimate) -> str:
    """A human-readable account of an offline estimate."""
    lines = [
        f"pass {e.pass_index} ({e.pass_index} recordings), optimizer {e.optimizer}, seed "
        f"{e.seed}: fitness {e.fitness:.6f}, {e.evaluations} evaluations, {e.seconds:.1f} s",
        f"{'parameter':<18} {'estimate':>9} {'spread':>8} {'error':>8}",
    ]
    for name, value in e.parameters.items():
        err = f"{e.errors[name]:8.3f}" if name in e.errors else f"{'n/a':>8}"
        val = f"{value:9.3f}" if isinstance(value, float) else f"{value:9d}"
        lines.append(f"{name:<18} {val} {e.spreads[name]:8.3f} {err}")
    if e.mean_mass_error is not None:
        lag_errors = [v for n, v in e.errors.items() if n.startswith("lag_")]
        lags = f", mean lag error {np.mean(lag_errors):.2f} steps" if lag_errors else ""
        lines.append(f"mean mass error {e.mean_mass_error:.3f} kg{lags}")
    return "\n".join(lines)


def dumps(e: OfflineEstimate) -> str:
    """The estimate as one JSON object."""
    return json.dumps(e.as_json(), indent=1)
