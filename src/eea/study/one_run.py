"""One run of a replication and its baselines, as a worker process or a Ray task runs it.

Run N of a replication seeded with S lives in ``DIR/run_NNN/`` with seed `run_seed(S, N)`;
besides an ordinary run directory it holds ``baselines.json`` and ``timing.json`` (wall
seconds of the run and of its baselines, on one worker, summed over every sitting).
"""

from __future__ import annotations

import json
import shutil
import time
import tomllib
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from eea.config import Config, from_dict, recorded_with, to_dict
from eea.config.toml_io import read_toml
from eea.errors import EeaError
from eea.rollout import Engine, make_engine
from eea.runs.checkpoint import read_checkpoint
from eea.runs.lock import LOCK_NAME, locked
from eea.runs.pinned import run_problem
from eea.runs.runner import TargetChoice, resume_run, start_run
from eea.runs.store import atomic_write, read_passes
from eea.runs.targets import SimulatedTarget, TargetSpec, parse_target
from eea.study.baselines import baselines_complete, run_baselines

BASELINES = "baselines.json"
TIMING = "timing.json"


def run_seed(seed: int, index: int) -> int:
    """The seed of run ``index`` of a replication seeded with ``seed``."""
    state = np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def run_dir(out: Path, index: int) -> Path:
    """The directory of run ``index`` of a replication."""
    return out / f"run_{index:03d}"


def run_failed(out: Path, index: int, err: BaseException) -> EeaError:
    """One line for a run that failed in a worker (never a worker's traceback)."""
    if isinstance(err, EeaError):
        why = str(err)
    elif isinstance(err, BrokenProcessPool):
        why = "its worker process died (killed, or out of memory)"
    else:
        why = f"{type(err).__name__}: {err}"
    return EeaError(
        f"run {index} ({run_dir(out, index)}) failed: {why}; finished runs are kept, and the "
        "same command resumes the others"
    )


def one_run(
    out: str,
    config_text: str,
    target_toml: str,
    target_name: str,
    index: int,
    baselines: bool = True,
) -> int:
    """Worker: run (or resume) run ``index`` and its baselines; one physics thread."""
    base = from_dict(tomllib.loads(config_text))
    config = base.replace("run", seed=run_seed(base.run.seed, index), threads=1)
    spec = parse_target(tomllib.loads(target_toml), target_name, config.estimation.max_lag)
    run = run_dir(Path(out), index)
    run.mkdir(parents=True, exist_ok=True)
    with locked(run, "run directory"):  # one writer: a user's eea resume of it is refused
        if not (run / "checkpoint.json").exists():  # stopped before its first checkpoint
            for p in run.iterdir():
                if p.name != LOCK_NAME:
                    shutil.rmtree(p) if p.is_dir() else p.unlink()
        _run_and_baselines(run, config, spec, baselines)
    return index


def _run_and_baselines(run: Path, config: Config, spec: TargetSpec, baselines: bool) -> None:
    engine = make_engine(config.run.engine, 1)
    started = time.monotonic()
    if (run / "checkpoint.json").exists():
        stopped = read_checkpoint(run)["finished"]
        # a replication extended to more passes extends its runs (an early-stopped one stays)
        resume_run(run, make_engine, threads=1, passes=None if stopped else config.run.passes)
    else:
        start_run(str(run), config, TargetChoice(spec=spec), engine)
    _add_time(run, "eea_s", time.monotonic() - started)
    started = time.monotonic()
    if baselines and ensure_baselines(run, config, spec, engine):
        _add_time(run, "baselines_s", time.monotonic() - started)


def ensure_baselines(run: Path, config: Config, spec: TargetSpec, engine: Engine) -> bool:
    """Compute what ``run/baselines.json`` lacks, or what ``config`` asks for anew.

    That is all of it, the baselines added since, or those with more controllers or another
    goal (an extended run). The run's config.toml then records ``config``'s ``[baselines]``.

    Returns:
        Whether anything was computed.
    """
    done = read_baselines(run)
    goal = read_passes(run)[-1]["target_distance"]
    if baselines_complete(done, config.baselines, truth=True, goal=goal):
        return False
    problem = run_problem(run, config)
    real = spec.robot_of(problem.robot)  # the target's own robot, where it has changes
    results = run_baselines(
        problem,
        engine,
        lambda: SimulatedTarget(problem.robot, spec, engine),
        goal,
        truth=spec.simulator(real),
        truth_robot=real if spec.changes else None,
        done=done,  # baselines.json of an earlier eea: only the new baselines are run
    )
    results["seed"] = config.run.seed
    # first: a crash between the two writes leaves baselines.json short of what
    # config.toml says, so the next call extends it again
    record_baselines_settings(run, config)
    atomic_write(run / BASELINES, json.dumps(results, indent=1).encode())
    return True


def record_baselines_settings(run: Path, config: Config) -> None:
    """Make the run's config.toml record ``config``'s ``[baselines]``.

    The file is rewritten only where it says otherwise.
    """
    wanted = to_dict(config)["baselines"]
    recorded = run / "config.toml"
    if read_toml(recorded, "config").get("baselines") != wanted:
        atomic_write(recorded, recorded_with(recorded, "baselines", **wanted).encode())


def read_baselines(run: Path) -> dict | None:
    """A run's baselines.json, or None where there is none (or it cannot be read)."""
    try:
        return json.loads((run / BASELINES).read_text())
    except (OSError, ValueError):
        return None


def _add_time(run: Path, key: str, seconds: float) -> None:
    """Add wall time to ``run/timing.json`` (summed over every sitting; one worker each)."""
    doc = read_timing(run)
    doc[key] = doc.get(key, 0.0) + seconds
    atomic_write(run / TIMING, json.dumps(doc, indent=1).encode())


def read_timing(run: Path) -> dict[str, float]:
    """A run's wall times (``eea_s``, ``baselines_s``), empty where none was recorded."""
    try:
        doc = json.loads((run / TIMING).read_text())
    except (OSError, ValueError):
        return {}
    return {k: float(v) for k, v in doc.items() if isinstance(v, (int, float))}
