"""A finished run's results kept in a few small text files, for a benchmark built over sittings.

A benchmark of many runs (examples/experiments/equal_trials.py) may take longer than one
sitting, and its run directories (pass files, checkpoints) may not outlive the machine. What
its tables read of a finished run is small: passes.csv (the champion's curve, each pass's
target and predicted distance) and baselines.json (each best-of-N baseline's target
distances). `keep` copies those, with the run's config.toml and run.json (what it was run
with, and by which eea) and the robot file's digest (kept.json), into a folder that can be
committed beside the published summary; `kept` gives that copy back to a later sitting in
place of the run, where it holds what the benchmark asks for, so only the runs not yet
kept are run again.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from eea.config import Config, to_dict
from eea.errors import ConfigError
from eea.runs.runner import RUN_META, run_config
from eea.runs.store import atomic_write, read_passes
from eea.study.baselines import baselines_complete
from eea.study.one_run import BASELINES, read_baselines

KEPT = ("passes.csv", BASELINES, "config.toml", RUN_META)
"""The files of a run that a kept copy holds (and ``kept.json``, written last)."""

MANIFEST = "kept.json"
"""What a kept copy was kept from: the robot file's SHA-256 (its path is the machine's)."""


def keep(run: Path, into: Path) -> Path:
    """Copy a finished run's results into ``into / run.name`` (replacing an older copy).

    Returns:
        The kept copy's folder.

    Raises:
        FileNotFoundError: if ``run`` lacks one of `KEPT` (it has no baselines yet).
    """
    missing = [name for name in KEPT if not (run / name).is_file()]
    if missing:
        raise FileNotFoundError(f"{str(run)!r} has no {', '.join(missing)} to keep")
    copy = into / run.name
    copy.mkdir(parents=True, exist_ok=True)
    (copy / MANIFEST).unlink(missing_ok=True)  # a copy without it is never used
    for name in KEPT:
        shutil.copyfile(run / name, copy / (name + ".part"))
    for name in KEPT:
        (copy / (name + ".part")).replace(copy / name)
    manifest = {"robot_sha256": robot_digest(to_dict(run_config(run))["robot"]["mjcf"])}
    atomic_write(copy / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())
    return copy


def kept(into: Path, name: str, config: Config, truth: bool = True) -> Path | None:
    """The kept copy of run ``name`` if it is the run ``config`` asks for, else None.

    It is where the copy was run with ``config`` (every section, the seed and passes
    included; ``[run] threads`` aside, which changes no result; an MJCF robot by the
    file's bytes, not its path, which differs between two clones), has all of its passes,
    or stopped early, and holds every baseline as ``config`` asks for them.

    Args:
        into: the folder of kept copies.
        name: the run directory's name.
        config: the configuration the benchmark runs this run with.
        truth: whether the target is simulated (then the oracle is asked for too).
    """
    copy = into / name
    if not all((copy / f).is_file() for f in (*KEPT, MANIFEST)):
        return None
    try:
        digest = json.loads((copy / MANIFEST).read_text())["robot_sha256"]
        asked = to_dict(config)
        recorded = to_dict(run_config(copy))
        same = _comparable(recorded, digest) == _comparable(
            asked, robot_digest(asked["robot"]["mjcf"])
        )
        rows = read_passes(copy)
    except (ConfigError, OSError, ValueError, KeyError, TypeError):  # unreadable, robot gone
        return None
    if not same or not rows:
        return None
    early = config.run.transfer_tolerance > 0 or config.run.stall_passes > 0
    if len(rows) != config.run.passes and not (early and len(rows) < config.run.passes):
        return None
    goal = rows[-1]["target_distance"]
    if not baselines_complete(read_baselines(copy), config.baselines, truth, goal=goal):
        return None
    return copy


def with_trials(config: Config, trials: int | None) -> Config:
    """``trials`` target trials for every method: the EEA's passes and each best of N.

    What the equal-trials benchmark runs with ``--trials`` (None: ``config`` as it is).
    """
    if trials is None:
        return config
    config = config.replace("run", passes=trials)
    return config.replace("baselines", best_of=trials, no_estimation_trials=trials)


def robot_digest(mjcf: str) -> str:
    """The SHA-256 of an MJCF robot file's bytes; "" for the built-in quadruped (no file)."""
    return hashlib.sha256(Path(mjcf).read_bytes()).hexdigest() if mjcf else ""


def _comparable(config: dict, digest: str) -> dict:
    """A configuration as a result depends on it: no thread count, the robot file's digest."""
    config = {section: dict(values) for section, values in config.items()}
    config["run"].pop("threads")
    config["robot"]["mjcf"] = digest
    return config
