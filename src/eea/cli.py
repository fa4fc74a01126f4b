"""The ``eea`` command: the only place that prints.

Every user error becomes one line on stderr and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from typing import TextIO

from eea import __version__
from eea.algorithm import PassRecord, Progress, run_cycle
from eea.config import Config, config_toml, load_config
from eea.errors import EeaError
from eea.robot import SENSOR_NAMES, build_robot
from eea.rollout import NumpyEngine
from eea.store import RunWriter, prepare_run_dir
from eea.target import SimulatedTarget, load_target


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eea",
        description="The estimation-exploration algorithm (Bongard & Lipson 2004): "
        "co-evolve a robot's controller and its simulator.",
    )
    parser.add_argument("--version", action="version", version=f"eea {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="run the estimation-exploration cycle into a directory")
    p.add_argument("--out", required=True, metavar="DIR", help="new run directory")
    p.add_argument("--config", metavar="FILE", help="TOML configuration (default: SPEC)")
    p.add_argument(
        "--target",
        default="paper",
        metavar="paper|FILE",
        help="hidden target: the paper's Table 1 or a target TOML file",
    )
    p.add_argument("--seed", type=int, help="overrides [run] seed")
    p.add_argument("--passes", type=int, help="overrides [run] passes")
    p.add_argument("--threads", type=int, help="overrides [run] threads (0: every core)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = sub.add_parser("config", help="print the complete default configuration as TOML")
    p.add_argument("--config", metavar="FILE", help="print this file's resolved configuration")

    p = sub.add_parser("model", help="print the robot's MJCF (open it in MuJoCo's viewer)")
    p.add_argument("--config", metavar="FILE", help="configuration whose [robot] to use")

    p = sub.add_parser("bench", help="rollout throughput against mujoco.rollout's ceiling")
    p.add_argument(
        "--threads",
        default="1",
        metavar="N[,N...]",
        help="thread counts to measure (default 1; 0 means every core)",
    )
    p.add_argument("--repeats", type=int, default=3, help="timings per measurement")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    return parser


def _resolve_config(args: argparse.Namespace) -> Config:
    config = load_config(args.config)
    overrides = {
        k: getattr(args, k)
        for k in ("seed", "passes", "threads")
        if getattr(args, k, None) is not None
    }
    return config.replace("run", **overrides) if overrides else config


class _Display:
    """Progress on stderr: a live status line on a terminal, one line per pass always."""

    def __init__(self, stream: TextIO, passes: int, quiet: bool) -> None:
        self.stream = stream
        self.passes = passes
        self.quiet = quiet
        self.live = stream.isatty() and not quiet
        self.start = time.monotonic()

    def progress(self, p: Progress) -> None:
        if self.live:
            self.stream.write(
                f"\r\033[Kpass {p.pass_index}/{self.passes}  {p.phase:<11} "
                f"generation {p.generation:>3}/{p.generations}  best {p.best_fitness:.6g}"
            )
            self.stream.flush()

    def finished(self, r: PassRecord) -> None:
        if self.quiet:
            return
        lags = " ".join(f"{n}={int(v)}" for n, v in zip(SENSOR_NAMES, r.lags))
        line = (
            f"pass {r.index:>3}/{self.passes}  sim {r.sim_distance:7.3f} m  target "
            f"{r.target_distance:7.3f} m  estimation {r.estimation.fitness:.5f}  lags {lags}  "
            f"[{time.monotonic() - self.start:.0f} s]"
        )
        self.stream.write(("\r\033[K" if self.live else "") + line + "\n")
        self.stream.flush()


def cmd_run(args: argparse.Namespace) -> int:
    """``eea run``: the cycle against a simulated target, written to a run directory."""
    config = _resolve_config(args)
    spec = load_target(args.target, config.estimation.max_lag)
    out = prepare_run_dir(args.out)
    robot = build_robot(config.robot)
    engine = NumpyEngine(config.run.threads)
    target = SimulatedTarget(robot, spec, engine)
    writer = RunWriter(out)
    writer.write_text("config.toml", config_toml(config))
    writer.write_text("truth.toml", spec.to_toml())
    display = _Display(sys.stderr, config.run.passes, args.quiet)
    for record in run_cycle(config, robot, engine, target, display.progress):
        writer.add_pass(record)
        display.finished(record)
    if not args.quiet:
        print(f"run written to {out}", file=sys.stderr)
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    """``eea config``: print the (default or given) configuration, resolved."""
    sys.stdout.write(config_toml(load_config(args.config)))
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    """``eea model``: print the robot's MJCF."""
    sys.stdout.write(build_robot(load_config(args.config).robot).mjcf)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``eea bench``: rollout throughput against the open-loop ceiling."""
    from eea.bench import format_rows, rows_as_dicts, run_bench
    from eea.rollout import default_threads

    try:
        threads = [int(x) for x in args.threads.split(",")]
    except ValueError:
        raise EeaError(
            f"--threads must be a comma-separated list of whole numbers, got {args.threads!r}"
        ) from None
    if any(n < 0 for n in threads) or args.repeats < 1:
        raise EeaError("--threads must be >= 0 and --repeats >= 1")
    threads = [n if n > 0 else default_threads() for n in threads]
    rows = run_bench(build_robot(), NumpyEngine, threads, repeats=args.repeats)
    if args.json:
        print(json.dumps({"engine": NumpyEngine.name, "rows": rows_as_dicts(rows)}, indent=2))
    else:
        print(
            f"engine: {NumpyEngine.name}; ceiling: mujoco.rollout replaying the same "
            "commands open loop"
        )
        print(format_rows(rows))
    return 0


COMMANDS = {"run": cmd_run, "config": cmd_config, "model": cmd_model, "bench": cmd_bench}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eea`` command."""
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except EeaError as err:
        print(f"eea: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("eea: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
