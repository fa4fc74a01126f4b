"""What the commands share: the configuration with command-line overrides, the engine."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from eea.config import Config, load_config
from eea.errors import EeaError
from eea.rollout import Engine, make_engine
from eea.runs.target_program import TrialError


def resolve_config(args: argparse.Namespace) -> Config:
    """The configuration with the command line's ``[run]`` overrides laid over it."""
    config = load_config(args.config)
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


def trial_failed(err: TrialError, out: Path) -> EeaError:
    """A failed target trial as one line that says how to go on."""
    return EeaError(f"{err}; everything so far is kept: continue with eea resume {out}")
