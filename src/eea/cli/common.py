"""What the commands share: the configuration with command-line overrides, the engine."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from eea.config import Config, preset_config
from eea.errors import EeaError, Stopped, WriteError
from eea.rollout import Engine, make_engine
from eea.runs.target_program import TrialError


def resolve_config(args: argparse.Namespace) -> Config:
    """The configuration with the command line's ``[run]`` overrides laid over it."""
    config = preset_config(getattr(args, "preset", None), args.config)
    overrides = {
        k: getattr(args, k)
        for k in ("seed", "passes", "threads", "engine")
        if getattr(args, k, None) is not None
    }
    return config.replace("run", **overrides) if overrides else config


def engine_for(name: str, threads: int, source: str = "") -> Engine:
    """The engine, with a missing compiled engine reported as one clear line.

    Args:
        name: the engine's name.
        threads: its threads.
        source: where the name came from, for the message (default: the configuration's
            ``[run] engine``).
    """
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            engine = make_engine(name, threads)
    except RuntimeError as err:
        where = source or f"[run] engine = {name!r}"
        raise EeaError(f"{where}: {err}") from None
    for w in caught:
        print(f"eea: warning: {w.message}", file=sys.stderr)
    return engine


def passes_kept(out: Path) -> str:
    """What a stopped run has kept, from its checkpoint (for the line that says so)."""
    try:
        done = int(json.loads((out / "checkpoint.json").read_text())["passes_done"])
    except (OSError, ValueError, KeyError, TypeError):
        return "nothing was checkpointed yet"
    return f"passes 1-{done} are checkpointed" if done else "no pass was finished yet"


def stopped(err: BaseException, out: Path) -> int:
    """Say in one line how a run stopped by a signal goes on; its exit status (130, 143)."""
    name, status = ("SIGTERM", 143) if isinstance(err, Stopped) else ("Ctrl-C (SIGINT)", 130)
    if not (out / "checkpoint.json").exists():
        print(f"eea: stopped by {name} before the run began", file=sys.stderr)
        return status
    print(
        f"eea: stopped by {name}; {passes_kept(out)}: continue with eea resume {out}",
        file=sys.stderr,
    )
    return status


def write_failed(err: WriteError, out: Path) -> WriteError:
    """A failed write during a run, with what was kept and how to go on."""
    return WriteError(
        f"{err}; {passes_kept(out)} and nothing written is damaged: fix the cause (free "
        f"space, permissions) and continue with eea resume {out}"
    )


def trial_failed(err: TrialError, out: Path) -> EeaError:
    """A failed target trial as one line that says how to go on."""
    return EeaError(f"{err}; everything so far is kept: continue with eea resume {out}")
