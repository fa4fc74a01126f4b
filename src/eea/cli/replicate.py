"""``eea replicate``, ``eea report`` and ``eea compare``: many runs, and what they show."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from eea.cli.common import engine_for
from eea.errors import EeaError, Stopped
from eea.runs.targets import load_target


def cmd_replicate(args: argparse.Namespace) -> int:
    """``eea replicate``: N runs on W workers, baselines, then the report (unless --no-report)."""
    from eea.config import from_dict
    from eea.outputs.report import write_report
    from eea.rollout import default_threads
    from eea.study.replicate import Status, asked_sections, replicate

    runs, sections = asked_sections(args.preset, args.config)
    config = from_dict(sections)
    runs = args.runs if args.runs is not None else runs
    workers = args.workers if args.workers is not None else default_threads()
    if runs < 1 or workers < 1:
        raise EeaError("--runs and --workers must be at least 1")
    spec = load_target(args.target, config.estimation.max_lag)
    live = sys.stderr.isatty() and not args.quiet
    started = time.monotonic()

    last: list[tuple[int, int]] = []

    def status(s: Status) -> None:
        if args.quiet or (not live and last and last[-1] == (s.done, s.passes_done)):
            return  # off a terminal, a line only when something changed
        last.append((s.done, s.passes_done))
        eta = "?" if s.eta_s is None else f"{s.eta_s / 60:.1f} min"
        line = (
            f"runs done {s.done}/{s.runs}, running {s.running}, passes {s.passes_done}/"
            f"{s.passes}, elapsed {(time.monotonic() - started) / 60:.1f} min, left ~{eta}"
        )
        print(
            ("\r\033[K" + line) if live else line,
            end="" if live else "\n",
            file=sys.stderr,
            flush=True,
        )

    try:
        out = replicate(
            args.out,
            runs,
            args.seed,
            workers,
            config,
            spec,
            args.preset,
            status,
            baselines=not args.no_baselines,
            ray_address=args.ray,
            sections=sections,
        )
    except (KeyboardInterrupt, Stopped) as err:
        name, code = ("SIGTERM", 143) if isinstance(err, Stopped) else ("Ctrl-C (SIGINT)", 130)
        print(
            ("\n" if live else "") + f"eea: replication stopped by {name}; finished runs and "
            "every run's checkpointed passes are kept: the same command continues the rest",
            file=sys.stderr,
        )
        return code
    if args.no_report:
        if not args.quiet:
            print(
                ("\n" if live else "") + f"replication written to {out}; its report: eea "
                f"report {out}",
                file=sys.stderr,
            )
        return 0
    report = write_report(out, engine=engine_for(config.run.engine, workers))
    if not args.quiet:
        print(("\n" if live else "") + f"report written to {report}", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``eea report``: the report of a run or replication directory."""
    from eea.outputs.report import write_report

    path = Path(args.dir)
    if not path.is_dir():
        raise EeaError(f"{str(path)!r} is not a directory")
    engine = None if args.no_sensitivity else engine_for("auto", 0)
    parts = ", ".join(
        ["figures", "claims"]
        + ([] if args.no_sensitivity else ["sensitivity"])
        + ([] if args.no_video else ["videos"])
    )
    print(f"eea: writing the report of {path} ({parts}) ...", file=sys.stderr, flush=True)
    started = time.monotonic()
    report = write_report(path, engine=engine, video=not args.no_video)
    took = time.monotonic() - started
    print(f"report written to {report} in {took:.0f} s", file=sys.stderr)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """``eea compare``: two replications side by side."""
    from eea.outputs.compare import compare

    for d in (args.a, args.b):
        if not Path(d).is_dir():
            raise EeaError(f"{d!r} is not a directory")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise EeaError(f"--out {args.out!r} exists and is not a directory")
    print(f"comparison written to {compare(Path(args.a), Path(args.b), out)}", file=sys.stderr)
    return 0
