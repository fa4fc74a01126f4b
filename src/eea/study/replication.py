"""The runs of a replication (or one run) read into arrays, for reports and comparisons."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eea.config import Config
from eea.errors import RunDirError
from eea.robot.simparams import LAG_NAMES, MASS_NAMES
from eea.runs.pinned import run_problem
from eea.runs.runner import run_config
from eea.runs.store import read_passes
from eea.runs.targets import read_truth


@dataclass(frozen=True)
class Replication:
    """The passes of every run of a replication, as arrays (runs, passes, ...).

    Attributes:
        dirs: the run directories.
        sim: (runs, passes) simulated distance of C_i.
        target: (runs, passes) target distance of C_i.
        trials: (runs, passes) target trials spent.
        increases: (runs, passes, b) estimated mass increases (bodies 1-9 of the
            quadruped; the body-mass parameters of another robot).
        lags: (runs, passes, s) estimated lags.
        fitness: (runs, passes) estimation fitness.
        predicted: (runs, passes) the exploration ensemble's predicted distance of C_i
            (the simulated distance without an ensemble, and in runs from before it).
        predicted_sd: (runs, passes) the prediction's SD (0 without an ensemble).
        spreads: (runs, passes, b + s) each mass and lag estimate's spread, or None for
            runs made before eea recorded it.
        true_increases: (b,) the truth, or None for a target without one (a real robot).
        true_lags: (s,) the truth, or None.
        mass_names: (b,) the mass columns.
        lag_names: (s,) the lag columns.
        names: (p,) every estimated parameter's column, in gene order.
        values: (runs, passes, p) every estimated parameter.
        true_values: (p,) their truth, or None.
        ranges: (p, 2) each parameter's [low, high].
        all_spreads: (runs, passes, p) every parameter's spread, or None.
        status: (runs, passes) each estimate's ``estimate_status`` (``ok``, ``ambiguous``,
            ``misfit``), or None for runs made before eea 0.5.
        baselines: per run, its baselines.json (or None).
        champion: (runs, passes) the champion's target distance after each pass (the
            farthest so far, for runs from before passes.csv recorded it).
        config: the first run's configuration (every run of a replication shares it, but
            for the seed).
    """

    dirs: list[Path]
    sim: np.ndarray
    target: np.ndarray
    trials: np.ndarray
    increases: np.ndarray
    lags: np.ndarray
    fitness: np.ndarray
    predicted: np.ndarray
    predicted_sd: np.ndarray
    spreads: np.ndarray | None
    true_increases: np.ndarray | None
    true_lags: np.ndarray | None
    baselines: list[dict | None]
    config: Config
    mass_names: tuple[str, ...] = MASS_NAMES
    lag_names: tuple[str, ...] = LAG_NAMES
    names: tuple[str, ...] = ()
    values: np.ndarray | None = None
    true_values: np.ndarray | None = None
    ranges: np.ndarray | None = None
    all_spreads: np.ndarray | None = None
    status: np.ndarray | None = None
    champion: np.ndarray | None = None


def load_replication(path: Path) -> Replication:
    """Read every run under ``path`` (or ``path`` itself, a single run).

    Only runs that finished every pass count, if any did (a replication still running
    reports its finished runs); otherwise runs are cut to the fewest passes any of them
    finished, so that arrays line up.

    Raises:
        RunDirError: if there is no finished pass to report.
    """
    dirs = sorted(d for d in path.glob("run_*") if (d / "passes.csv").exists())
    if not dirs and (path / "passes.csv").exists():
        dirs = [path]
    rows = [read_passes(d) for d in dirs]
    dirs = [d for d, r in zip(dirs, rows) if r]
    rows = [r for r in rows if r]
    if not rows:
        raise RunDirError(f"{str(path)!r} holds no finished pass to report")
    config = run_config(dirs[0])
    passes = config.run.passes
    complete = [i for i, r in enumerate(rows) if len(r) == passes]
    if complete and len(complete) < len(rows):
        dirs, rows = [dirs[i] for i in complete], [rows[i] for i in complete]
    n = min(len(r) for r in rows)

    def col(name: str, fallback: str | None = None) -> np.ndarray:
        if fallback is not None and name not in rows[0][0]:
            return col(fallback) * (0.0 if fallback == "pass" else 1.0)
        return np.array([[row[name] for row in r[:n]] for r in rows])

    header = tuple(rows[0][0])
    problem = run_problem(dirs[0], config)  # every run ran the same robot
    robot, space = problem.robot, problem.space
    names = tuple(c for c in space.names if c in header)
    masses = tuple(c for c in names if c.startswith("mass_increase_"))
    lag_cols = tuple(c for c in names if c.startswith("lag_"))
    truth = read_truth(dirs[0])
    true_inc = true_lag = true_all = None
    if truth is not None:
        true = dict(zip(space.names, truth.truth(robot, space)))
        true_all = np.array([true[m] for m in names])
        true_inc = np.array([true[m] for m in masses])
        true_lag = np.array([true[m] for m in lag_cols]).astype(np.int64)
    bounds = dict(zip(space.names, zip(space.low, space.high)))
    baselines = []
    for d in dirs:
        file = d / "baselines.json"
        try:
            baselines.append(json.loads(file.read_text()) if file.exists() else None)
        except (OSError, ValueError) as err:
            raise RunDirError(
                f"{str(file)!r} is damaged ({err}); delete it and run eea replicate again "
                "to recompute it"
            ) from None
    return Replication(
        dirs=dirs,
        sim=col("sim_distance"),
        target=col("target_distance"),
        champion=(
            col("best_target_distance")
            if "best_target_distance" in header
            else np.fmax.accumulate(col("target_distance"), axis=1)
        ),
        trials=col("target_trials"),
        increases=np.stack([col(m) for m in masses], axis=2)
        if masses
        else np.zeros((len(rows), n, 0)),
        lags=np.stack([col(lag) for lag in lag_cols], axis=2)
        if lag_cols
        else np.zeros((len(rows), n, 0)),
        fitness=col("estimation_fitness"),
        predicted=col("predicted_distance", "sim_distance"),
        predicted_sd=col("predicted_sd", "pass"),
        spreads=(
            np.stack([col(f"{n}_sd") for n in (*masses, *lag_cols)], axis=2)
            if all(f"{n}_sd" in r[0] for r in rows for n in (*masses, *lag_cols))
            else None
        ),
        true_increases=true_inc,
        true_lags=true_lag,
        baselines=baselines,
        config=config,
        mass_names=masses,
        lag_names=lag_cols,
        names=names,
        values=np.stack([col(m) for m in names], axis=2),
        true_values=true_all,
        ranges=np.array([bounds[m] for m in names]),
        all_spreads=(
            np.stack([col(f"{m}_sd") for m in names], axis=2)
            if all(f"{m}_sd" in r[0] for r in rows for m in names)
            else None
        ),
        status=col("estimate_status") if all("estimate_status" in r[0] for r in rows) else None,
    )
