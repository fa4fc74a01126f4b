"""How much a controller's distance depends on the exact physics (docs/spec.md §12).

For a controller and a simulator, the spread of its forward distance over K simulators
perturbed a little: every body's mass moved by ``+-delta`` kg (sign drawn per body and
sample), or every sensor's lag moved by -1, 0 or +1 step (drawn per sensor and sample,
kept >= 0). A gait whose distance is a property of the controller has a spread near 0;
a chaotic gait, one the simulator's remaining error can overturn, has a spread that is a
large share of its distance even for deltas far below what the estimation can resolve.

``eea sensitivity RUN_DIR`` measures it for each pass's controller in the simulator it was
evolved in; ``eea report`` caches the same numbers in ``RUN_DIR/sensitivity.json``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eea.cycle.metrics import forward_distance
from eea.errors import RunDirError
from eea.robot.model import Robot
from eea.robot.simparams import SimParams, concat
from eea.rollout import Engine
from eea.runs.pinned import run_problem
from eea.runs.runner import run_config
from eea.runs.store import atomic_write, load_pass, read_passes
from eea.runs.writer import pass_simulator

MASS_DELTAS: tuple[float, ...] = (1e-4, 1e-3, 1e-2)
"""Mass perturbations measured by default (kg)."""
LAG = "lag_1"
"""Name of the +-1-step lag perturbation."""


def perturbation_names(deltas: tuple[float, ...] = MASS_DELTAS) -> tuple[str, ...]:
    """Names of the perturbations, in table order: ``mass_1e-04`` ..., ``lag_1``."""
    return (*(f"mass_{d:.0e}" for d in deltas), LAG)


def perturbed(
    simulator: SimParams, name: str, delta: float, k: int, rng: np.random.Generator
) -> SimParams:
    """K simulators around one.

    Args:
        simulator: batch 1.
        name: ``mass`` (every mass +-delta kg) or ``lag`` (every lag -1, 0 or +1 step).
        delta: the mass perturbation (kg); ignored for ``lag``.
        k: samples.
        rng: the generator.

    Returns:
        K simulators (delta = 0: K exact copies).
    """
    base = simulator.tile(k)
    if name == "mass":
        cols = base.mass_columns()
        signs = rng.choice(np.array([-1.0, 1.0]), size=(k, len(cols)))
        values = base.values.copy()
        values[:, cols] = values[:, cols] + delta * signs
        return SimParams(values, base.lags, base.fields)
    if name == "lag":
        lags = np.maximum(base.lags + rng.integers(-1, 2, base.lags.shape), 0)
        return SimParams(base.values, lags, base.fields)
    raise ValueError(f"perturbation must be mass or lag, got {name!r}")


@dataclass(frozen=True)
class Spread:
    """The distances of one controller under one perturbation.

    Attributes:
        name: the perturbation (`perturbation_names`).
        distance: the distance in the unperturbed simulator (m).
        mean: mean distance over the K perturbed simulators (m).
        sd: their sample SD (m).
        relative: sd / max(|distance|, 0.1 m).
    """

    name: str
    distance: float
    mean: float
    sd: float
    relative: float


def distance_spread(
    robot: Robot,
    engine: Engine,
    controller: np.ndarray,
    simulator: SimParams,
    steps: int,
    samples: int,
    rng: np.random.Generator,
    deltas: tuple[float, ...] = MASS_DELTAS,
) -> list[Spread]:
    """The spread of a controller's distance under each perturbation, in one batch.

    Args:
        robot: the robot.
        engine: the engine.
        controller: (weights,) the controller.
        simulator: the simulator to perturb, batch 1.
        steps: control steps of each rollout.
        samples: K, perturbed simulators per perturbation (>= 2).
        rng: the generator (draws the mass signs delta by delta, then the lag moves).
        deltas: mass perturbations (kg).

    Returns:
        One `Spread` per perturbation, in `perturbation_names` order.
    """
    if samples < 2:
        raise ValueError(f"samples must be at least 2, got {samples}")
    sims = [simulator] + [perturbed(simulator, "mass", d, samples, rng) for d in deltas]
    sims.append(perturbed(simulator, "lag", 0.0, samples, rng))
    batch = concat(sims)
    result = engine.rollout(robot, batch, np.repeat(controller[None], len(batch), 0), steps)
    d = forward_distance(result.com, robot.forward)
    base, rest = float(d[0]), d[1:].reshape(len(deltas) + 1, samples)
    scale = max(abs(base), 0.1)
    spreads = []
    for name, row in zip(perturbation_names(deltas), rest):
        rel = row - base  # exactly 0 for exact copies, whatever the summation order
        sd = float(rel.std(ddof=1))
        spreads.append(Spread(name, base, base + float(rel.mean()), sd, sd / scale))
    return spreads


def as_dict(spreads: list[Spread]) -> dict[str, dict[str, float]]:
    """Spreads as ``{name: {distance, mean, sd, relative}}`` (JSON-ready)."""
    return {s.name: {k: v for k, v in asdict(s).items() if k != "name"} for s in spreads}


def pass_rng(seed: int, pass_index: int) -> np.random.Generator:
    """The generator of one pass's sensitivity measurement."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(pass_index,)))


CACHE = "sensitivity.json"


def run_sensitivity(
    out: Path,
    engine: Engine,
    samples: int = 8,
    seed: int = 0,
    passes: list[int] | None = None,
    cache: bool = False,
) -> dict[int, list[Spread]]:
    """The sensitivity of each pass's controller C_i in the simulator it was evolved in.

    Args:
        out: a run directory.
        engine: the engine.
        samples: K per perturbation.
        seed: the measurement's seed (pass p draws from ``SeedSequence(seed, (p,))``).
        passes: which passes (from 1); None: every finished pass.
        cache: read and extend ``out/sensitivity.json`` (kept per (samples, seed)).

    Returns:
        ``{pass: spreads}``.

    Raises:
        RunDirError: if the run has no such pass.
    """
    rows = read_passes(out)
    done = [int(r["pass"]) for r in rows]
    wanted = done if passes is None else passes
    missing = [p for p in wanted if p not in done]
    if missing:
        raise RunDirError(f"{str(out)!r} has no pass {missing[0]} (finished passes: 1-{len(done)})")
    key = f"samples={samples},seed={seed}"
    doc: dict[str, dict] = {}
    if cache and (out / CACHE).exists():
        try:
            doc = json.loads((out / CACHE).read_text())
        except (OSError, ValueError):
            doc = {}  # a damaged cache is recomputed
    stored: dict[str, dict] = doc.get(key, {})
    config = run_config(out)
    problem = None
    result: dict[int, list[Spread]] = {}
    for p in wanted:
        if str(p) in stored:
            result[p] = [Spread(name, **v) for name, v in stored[str(p)].items()]
            continue
        problem = problem or run_problem(out, config)
        arrays = load_pass(out, p)
        sim = pass_simulator(arrays, problem.space)
        result[p] = distance_spread(
            problem.robot,
            engine,
            arrays["controller"],
            sim,
            config.exploration.steps,
            samples,
            pass_rng(seed, p),
        )
        stored[str(p)] = as_dict(result[p])
    if cache and problem is not None:
        doc[key] = stored
        atomic_write(out / CACHE, json.dumps(doc, indent=1).encode())
    return result


def random_controllers_sensitivity(
    robot: Robot,
    engine: Engine,
    n: int,
    steps: int,
    samples: int,
    seed: int = 0,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The sensitivity of ``n`` random controllers in the robot's default simulator.

    For judging a robot's physical defaults: a robot whose walk is needlessly chaotic
    shows a large spread already for random gaits.

    Args:
        robot: the robot.
        engine: the engine.
        n: controllers, genes uniform in [-1, 1] from ``SeedSequence(seed, (0,))``.
        steps: control steps of each rollout.
        samples: K per perturbation.
        seed: the seed (controller c's perturbations come from ``SeedSequence(seed, (c + 1,))``).

    Returns:
        ``(distances, relative)``: (n,) distances in the default simulator and, per
        perturbation name, (n,) SD / max(|distance|, 0.1 m).
    """
    genomes = pass_rng(seed, 0).uniform(-1.0, 1.0, (n, robot.shape.weights))
    default = SimParams.default(robot)
    distances = np.empty(n)
    relative = {name: np.empty(n) for name in perturbation_names()}
    for c in range(n):
        spreads = distance_spread(
            robot, engine, genomes[c], default, steps, samples, pass_rng(seed, c + 1)
        )
        distances[c] = spreads[0].distance
        for s in spreads:
            relative[s.name][c] = s.relative
    return distances, relative


def random_summary(
    distances: np.ndarray,
    relative: dict[str, np.ndarray],
    samples: int,
    seed: int,
    robot: dict[str, Any],
) -> dict[str, Any]:
    """What ``eea sensitivity --random`` reports of `random_controllers_sensitivity`.

    Args:
        distances: (n,) the controllers' distances in the default simulator (m).
        relative: per perturbation, (n,) SD / max(|distance|, 0.1 m).
        samples: K, perturbed simulators per controller and perturbation.
        seed: the seed they came from.
        robot: the ``[robot]`` section they were measured on, as plain values.

    Returns:
        Plain JSON-ready values: the mean |distance| and the median relative SD, of all
        controllers and of the best quarter (by distance).
    """
    n = len(distances)
    best = np.argsort(-distances)[: max(1, n // 4)]
    return {
        "controllers": n,
        "samples": samples,
        "seed": seed,
        "robot": robot,
        "mean_abs_distance": float(np.abs(distances).mean()),
        "best_quarter_mean_distance": float(distances[best].mean()),
        "median_relative_sd": {k: float(np.median(v)) for k, v in relative.items()},
        "best_quarter_median_relative_sd": {
            k: float(np.median(v[best])) for k, v in relative.items()
        },
    }
