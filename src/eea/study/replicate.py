"""Many independent runs and their baselines, on a pool of worker processes.

``DIR/replication.json`` records what was asked (runs, seed, preset, target);
``DIR/config.toml`` the resolved configuration shared by every run; ``DIR/run_NNN/`` is
an ordinary run directory (seed `run_seed(S, N)`) plus ``baselines.json`` and
``timing.json`` (wall seconds of the run and of its baselines, on one worker). A replication
that is stopped and started again skips finished runs, resumes interrupted ones from
their checkpoints, and computes missing baselines; asked for more runs, it adds them
(run N's seed depends on N only); asked for more passes or a larger best of N, it extends
every run and its baselines to them (`eea.runs.runner.resume_run`'s ``passes``).
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eea.config import (
    PAPER,
    Config,
    RetiredError,
    config_toml,
    from_dict,
    overlay_file,
    to_dict,
    with_legacy,
)
from eea.errors import ConfigError, RunDirError, Stopped
from eea.runs.lock import LOCK_NAME, locked
from eea.runs.runner import TargetChoice, checked_problem
from eea.runs.store import atomic_write, read_passes
from eea.runs.targets import TargetSpec
from eea.study.baselines import baselines_complete
from eea.study.one_run import one_run, read_baselines, run_dir, run_failed
from eea.version import __version__

PRESETS: dict[str, tuple[int, dict[str, dict[str, Any]]]] = {
    # name: (runs, configuration over the defaults)
    "paper": (50, PAPER),
    # The paper's settings with robust exploration (SPEC §12). Chosen by
    # examples/experiments/transfer_test.py against examples/targets/dev.toml (not Table 1):
    # exploring in a simulator whose masses are off by N(0, 0.3 kg), cvar over 4 members with
    # 0.3 kg noise transferred at 0.97-1.12 of its prediction and walked furthest on the
    # target (docs/results/README.md).
    "robust": (
        50,
        {
            **PAPER,
            "exploration": {  # over the paper's (its noise source, no trust), as measured
                **PAPER["exploration"],
                "ensemble": 4,
                "ensemble_mass_sd": 0.3,
                "ensemble_lag_jitter": 1,
                "aggregate": "cvar",
                "cvar_fraction": 0.5,
            },
        },
    ),
    "quick": (
        6,
        {
            "run": {"passes": 5},
            "exploration": {"population": 40, "generations": 10},
            "estimation": {"population": 40, "generations": 10},
            "baselines": {
                "no_estimation_trials": 3,
                "target_generations": 30,
                "noise_simulators": 3,
            },
        },
    ),
}
META = "replication.json"


def asked_sections(preset: str, config_path: str | None) -> tuple[int, dict[str, Any]]:
    """The preset's run count and its sections with a configuration file over them.

    The sections are what was asked, before the defaults fill the rest.
    """
    if preset not in PRESETS:
        raise ConfigError(f"--preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    runs, raw = PRESETS[preset]
    return runs, raw if config_path is None else overlay_file(raw, config_path)


def resolve(preset: str, config_path: str | None) -> tuple[int, Config]:
    """The preset's run count and configuration, a configuration file over it."""
    runs, raw = asked_sections(preset, config_path)
    return runs, from_dict(raw)


Job = tuple[str, str, str, bool]
"""What every run of a replication shares: configuration TOML, target TOML, target name,
whether to run the baselines."""


def _die_with_parent() -> None:
    """Pool initializer: on Linux, have the kernel end this worker when its driver dies.

    A driver killed outright (SIGKILL, or SIGTERM, which the pool does not forward) would
    otherwise leave its workers running the same runs as a replication started again,
    both writing the same files. Elsewhere a no-op.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
        return
    if os.getppid() == 1:  # the driver died before the call: go now
        os._exit(1)


PR_SET_PDEATHSIG = 1
"""prctl option: the signal this process gets when its parent thread dies."""


def _run_on_pool(
    out: Path, todo: list[int], job: Job, workers: int, report: Callable[[int, int], None]
) -> None:
    """Run the runs ``todo`` on local worker processes; fail fast on the first error."""
    context = multiprocessing.get_context("spawn")
    text, target_text, name, baselines = job
    with ProcessPoolExecutor(
        max_workers=max(1, workers), mp_context=context, initializer=_die_with_parent
    ) as pool:
        index: dict[Future[int], int] = {
            pool.submit(one_run, str(out), text, target_text, name, i, baselines): i for i in todo
        }
        pending: set[Future[int]] = set(index)
        try:
            while pending:
                finished, pending = wait(pending, timeout=2.0, return_when=FIRST_COMPLETED)
                for future in finished:
                    err = future.exception()
                    if err is not None:  # fail fast: drop what has not started, keep the rest
                        pool.shutdown(wait=True, cancel_futures=True)
                        raise run_failed(out, index[future], err)
                report(len(pending), workers)
        except (KeyboardInterrupt, Stopped):
            # Ctrl-C or SIGTERM: end the workers now instead of waiting for their runs (what
            # they have checkpointed is kept; the same command resumes the rest)
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def _same_config(found: Any, config: Config, version: str | None = None) -> bool:
    """Whether a recorded configuration is this one, fields added since taking defaults.

    A replication made before a new configuration field existed continues under a
    later eea as long as that field keeps its default (which reproduces the old
    behaviour).
    """
    try:
        return _extension(found, config, version) is False
    except (RunDirError, RetiredError):  # fewer passes or controllers; a retired setting
        return False


_SIZES = (("run", "passes"), ("baselines", "best_of"), ("baselines", "no_estimation_trials"))
"""The fields a replication can be extended in: its runs' passes and the best of N."""


def _extension(found: Any, config: Config, version: str | None) -> bool | None:
    """Whether ``config`` extends a recorded configuration, or None if it is another one.

    Returns:
        True where it asks more in some field of `_SIZES`, False for the same configuration.

    Raises:
        RunDirError: if ``config`` asks fewer passes or controllers than were recorded.
    """
    try:
        old = from_dict(with_legacy(found, version, "this replication"))
    except RetiredError:
        raise
    except (ConfigError, TypeError, AttributeError):
        return None
    grown = old
    for section, field in _SIZES:
        grown = grown.replace(section, **{field: getattr(getattr(config, section), field)})
    if grown != config:
        return None
    for section, field in _SIZES:
        was, now = getattr(getattr(old, section), field), getattr(getattr(config, section), field)
        if now < was:
            raise RunDirError(
                f"[{section}] {field} = {now} is fewer than this replication's {was}; a "
                "replication can be extended, not shortened (choose a new directory)"
            )
    return grown != old


def continued_config(
    found: Any, config: Config, version: str | None, asked: dict[str, Any] | None
) -> tuple[Config, bool] | None:
    """The configuration a replication continues with, and whether it is extended.

    ``config`` itself where it is the recorded one (or extends it); else, where the same
    sections (``asked``: the preset and file, before defaults) resolved with the defaults
    of the eea that recorded the replication (``version``) are, that configuration: the
    same command continues a replication after a default changed, with what it started
    with. None for another configuration.

    Raises:
        RunDirError: if it asks fewer passes or controllers than were recorded.
    """
    extended = _extension(found, config, version)
    if extended is not None:
        return config, extended
    if asked is None:
        return None
    try:
        then = from_dict(with_legacy(asked, version)).replace("run", seed=config.run.seed)
    except (ConfigError, TypeError, AttributeError):
        return None
    extended = _extension(found, then, version)
    return None if extended is None else (then, extended)


def _checkpoint(run: Path) -> dict[str, Any]:
    """A run's checkpoint as it stands (empty if there is none yet), for progress only."""
    try:
        return dict(json.loads((run / "checkpoint.json").read_text()))
    except (OSError, ValueError):
        return {}


def _passes_done(run: Path) -> int:
    return int(_checkpoint(run).get("passes_done", 0))


def _finished(run: Path, config: Config, baselines: bool = True) -> bool:
    """Whether a run has its passes (or stopped early) and, if asked, its baselines."""
    doc = _checkpoint(run)
    if not (doc.get("finished") or doc.get("passes_done") == config.run.passes):
        return False
    if not baselines:
        return True
    goal = read_passes(run)[-1]["target_distance"]  # as the baselines were made for
    return baselines_complete(read_baselines(run), config.baselines, truth=True, goal=goal)


@dataclass(frozen=True)
class Status:
    """Progress of a replication (for displays).

    Attributes:
        done: runs finished (with their baselines).
        running: runs in progress.
        runs: runs in all.
        passes_done: passes finished over all runs.
        passes: passes in all.
        eta_s: estimated seconds left, or None before there is anything to go by.
    """

    done: int
    running: int
    runs: int
    passes_done: int
    passes: int
    eta_s: float | None


def replicate(
    out_arg: str,
    runs: int,
    seed: int,
    workers: int,
    config: Config,
    spec: TargetSpec,
    preset: str,
    status: Callable[[Status], None] | None = None,
    baselines: bool = True,
    ray_address: str | None = None,
    sections: dict[str, Any] | None = None,
) -> Path:
    """Run (or continue) a replication into ``out_arg``.

    ``sections`` are the preset and file as asked, before defaults (`asked_sections`):
    given, a replication recorded by an older eea continues with its recorded
    configuration where these sections gave it under that eea's defaults
    (`continued_config`), although a default has changed since.

    ``ray_address`` runs every run as a Ray task instead of on local worker processes
    (`eea.study.ray_backend`; ``"local"`` starts a local Ray instance, ``"auto"`` joins the
    cluster this machine belongs to, or a cluster's address); results are identical.

    ``baselines=False`` runs the EEA only (a replication compared with another one on the
    same seeds, whose baselines serve both: the baselines never use an ensemble).

    Raises:
        RunDirError: if the directory holds something else or another replication.
    """
    out = Path(out_arg)
    config = config.replace("run", seed=seed)
    checked_problem(config, TargetChoice(spec=spec))  # a bad robot or target: before any file
    asked = {
        "format": 1,
        "runs": runs,
        "seed": seed,
        "preset": preset,
        "target": spec.name,
        "config": to_dict(config),
    }
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {str(out)!r} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise RunDirError(f"--out {str(out)!r} cannot be created: {err.strerror}") from None
    with locked(out, "replication directory"):
        _replicate(
            out, runs, workers, config, spec, asked, status, baselines, ray_address, sections
        )
    return out


def _replicate(
    out: Path,
    runs: int,
    workers: int,
    config: Config,
    spec: TargetSpec,
    asked: dict[str, Any],
    status: Callable[[Status], None] | None,
    baselines: bool,
    ray_address: str | None,
    sections: dict[str, Any] | None = None,
) -> None:
    if (out / META).exists():
        try:
            found = json.loads((out / META).read_text())
        except (OSError, ValueError) as err:
            raise RunDirError(f"{str(out / META)!r} is damaged ({err})") from None
        mismatch = [k for k in ("seed", "target") if found.get(k) != asked[k]]
        continued = continued_config(found.get("config"), config, found.get("eea"), sections)
        if continued is None:
            mismatch.append("config")
        config, extended = continued or (config, False)
        asked = {**asked, "config": to_dict(config)}
        if mismatch:
            raise RunDirError(
                f"{str(out)!r} holds a replication with other {', '.join(mismatch)}; "
                "continue it with the same arguments or choose a new directory"
            )
        if extended:  # more passes or controllers: each run is extended to them
            atomic_write(out / "config.toml", config_toml(config).encode())
            found["config"] = asked["config"]
        if found.get("runs") != runs or extended:  # more (or fewer) runs: run i keeps its seed
            found["runs"] = runs
            atomic_write(out / META, json.dumps(found, indent=1).encode())
    else:
        if any(p.name != LOCK_NAME for p in out.iterdir()):
            raise RunDirError(f"--out {str(out)!r} is not empty and holds no replication")
        atomic_write(out / META, json.dumps({**asked, "eea": __version__}, indent=1).encode())
        atomic_write(out / "config.toml", config_toml(config).encode())
        atomic_write(out / "truth.toml", spec.to_toml().encode())
    dirs = [run_dir(out, i) for i in range(runs)]
    todo = [i for i, d in enumerate(dirs) if not _finished(d, config, baselines)]
    total = runs * config.run.passes
    start_passes = sum(_passes_done(d) for d in dirs)
    started = time.monotonic()
    text = config_toml(config)
    target_text = spec.to_toml()
    job = (text, target_text, spec.name, baselines)

    def report(pending: int, parallel: int) -> None:
        if status is None:
            return
        passes = sum(_passes_done(d) for d in dirs)
        gained = passes - start_passes
        elapsed = time.monotonic() - started
        eta = elapsed / gained * (total - passes) if gained > 0 else None
        done = sum(_finished(d, config, baselines) for d in dirs)
        status(Status(done, min(pending, max(1, parallel)), runs, passes, total, eta))

    if ray_address is not None:
        from eea.study.ray_backend import run_on_ray

        run_on_ray(out, todo, job, ray_address, report)
    else:
        _run_on_pool(out, todo, job, workers, report)
