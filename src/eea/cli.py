"""The ``eea`` command: the only place that prints.

Every user error becomes one line on stderr and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from eea.algorithm import PassRecord, Progress
from eea.cli_parser import build_parser
from eea.config import Config, config_toml, load_config, to_dict
from eea.errors import EeaError
from eea.robot import SENSOR_NAMES, robot_for
from eea.rollout import Engine, make_engine, quiet_mujoco_warnings
from eea.runner import ResumeInfo, TargetChoice, resume_run, start_run
from eea.target import SimulatedTarget, load_target
from eea.target_cmd import TrialError, check_command, parse_request, recording_json


def _resolve_config(args: argparse.Namespace) -> Config:
    config = load_config(args.config)
    overrides = {
        k: getattr(args, k)
        for k in ("seed", "passes", "threads", "engine")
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


def _engine(name: str, threads: int, source: str = "") -> Engine:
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


def _trial_failed(err: TrialError, out: Path) -> EeaError:
    return EeaError(f"{err}; everything so far is kept: continue with eea resume {out}")


def cmd_run(args: argparse.Namespace) -> int:
    """``eea run``: the cycle against a target, written to a run directory."""
    config = _resolve_config(args)
    if args.target_cmd is not None:
        if args.target is not None:
            raise EeaError("give either --target or --target-cmd, not both")
        check_command(args.target_cmd)  # before anything is written
        choice = TargetChoice(command=args.target_cmd)
    else:
        choice = TargetChoice(spec=load_target(args.target or "paper", config.estimation.max_lag))
    source = f"--engine {args.engine}" if args.engine else ""
    engine = _engine(config.run.engine, config.run.threads, source)
    display = _Display(sys.stderr, config.run.passes, args.quiet)
    try:
        out = start_run(args.out, config, choice, engine, display.progress, display.finished)
    except TrialError as err:
        raise _trial_failed(err, Path(args.out)) from None
    if not args.quiet:
        print(f"run written to {out}", file=sys.stderr)
    return 0


def cmd_resume(args: argparse.Namespace) -> int:
    """``eea resume``: continue a stopped run."""
    out = Path(args.dir)
    display = _Display(sys.stderr, 0, args.quiet)

    def found(info: ResumeInfo) -> None:
        display.passes = info.config.run.passes
        if not args.quiet:
            extra = f"; removed {len(info.cleaned)} partial writes" if info.cleaned else ""
            print(
                f"resuming {out}: {info.passes_done} passes done, {info.trials_in_ledger} "
                f"target trials in the ledger, engine {info.engine}{extra}",
                file=sys.stderr,
            )

    def engine(name: str, threads: int) -> Engine:
        if args.engine:
            return _engine(name, threads, f"--engine {args.engine}")
        return _engine(
            name, threads, f"this run's engine {name!r} (continue on another with --engine)"
        )

    try:
        state = resume_run(
            out,
            engine,
            args.threads,
            args.engine,
            args.target_cmd,
            display.progress,
            display.finished,
            found,
        )
    except TrialError as err:
        raise _trial_failed(err, out) from None
    if not args.quiet:
        print(f"run complete: {state.passes_done} passes in {out}", file=sys.stderr)
    return 0


def cmd_target(args: argparse.Namespace) -> int:
    """``eea target``: answer one trial request (stdin) with a recording (stdout)."""
    config = load_config(args.config)
    spec = load_target(args.target, config.estimation.max_lag)
    robot = robot_for(config)
    try:
        controller, steps = parse_request(json.loads(sys.stdin.read()), robot.shape)
    except ValueError as err:
        raise EeaError(f"the trial request is not valid JSON: {err}") from None
    target = SimulatedTarget(robot, spec, _engine(config.run.engine, 1))
    json.dump(recording_json(target.trial(controller, steps)), sys.stdout)
    sys.stdout.write("\n")
    return 0


def cmd_replicate(args: argparse.Namespace) -> int:
    """``eea replicate``: N runs on W workers, baselines, then the report."""
    from eea.replicate import Status, replicate, resolve
    from eea.report import write_report
    from eea.rollout import default_threads

    runs, config = resolve(args.preset, args.config)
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
    )
    report = write_report(out, engine=_engine(config.run.engine, workers))
    if not args.quiet:
        print(("\n" if live else "") + f"report written to {report}", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``eea report``: the report of a run or replication directory."""
    from eea.report import write_report

    path = Path(args.dir)
    if not path.is_dir():
        raise EeaError(f"{str(path)!r} is not a directory")
    engine = None if args.no_sensitivity else _engine("auto", 0)
    report = write_report(path, engine=engine, video=not args.no_video)
    print(f"report written to {report}", file=sys.stderr)
    return 0


def cmd_estimate(args: argparse.Namespace) -> int:
    """``eea estimate``: the estimation of one pass re-run on the run's recordings."""
    from eea.offline import dumps, estimate_offline, format_estimate
    from eea.runner import read_run

    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise EeaError(f"--seed must be in [0, 2^63 - 1], got {args.seed}")
    if args.threads < 0:
        raise EeaError(f"--threads must be >= 0, got {args.threads}")
    out = Path(args.dir)
    _, meta, _ = read_run(out)
    engine = _engine(meta["engine"], args.threads, f"this run's engine {meta['engine']!r}")
    result = estimate_offline(
        out, engine, args.pass_index, args.config, args.optimizer, args.seed, args.chain
    )
    print(dumps(result) if args.json else format_estimate(result))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """``eea export``: the estimated simulator of a pass as MJCF."""
    from eea.export import export_pass
    from eea.store import atomic_write

    target = Path(args.out)
    if not target.parent.is_dir():
        raise EeaError(f"--out {args.out!r}: directory {str(target.parent)!r} does not exist")
    if target.is_dir():
        raise EeaError(f"--out {args.out!r} is a directory; give a file name")
    document, p = export_pass(Path(args.dir), args.pass_index)
    atomic_write(target, document.encode())
    print(f"pass {p}'s estimated simulator written to {target}", file=sys.stderr)
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    """``eea video``: render a pass's controller to MP4."""
    from eea.store import read_passes
    from eea.video import make_video

    out = Path(args.dir)
    if not (out / "passes.csv").exists():
        raise EeaError(f"{args.dir!r} is not a run directory (no passes.csv)")
    p = args.pass_index or len(read_passes(out))
    target = Path(args.out) if args.out else out / f"video_pass_{p:03d}.mp4"
    if not target.parent.is_dir():
        raise EeaError(f"--out {str(target)!r}: directory {str(target.parent)!r} does not exist")
    frames = make_video(out, p, target, args.side_by_side)
    print(f"{frames} frames written to {target}", file=sys.stderr)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """``eea compare``: two replications side by side."""
    from eea.compare import compare

    for d in (args.a, args.b):
        if not Path(d).is_dir():
            raise EeaError(f"{d!r} is not a directory")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise EeaError(f"--out {args.out!r} exists and is not a directory")
    print(f"comparison written to {compare(Path(args.a), Path(args.b), out)}", file=sys.stderr)
    return 0


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """``eea sensitivity``: the spread of each pass's distance under small perturbations."""
    from eea.checkpoint import read_checkpoint
    from eea.sensitivity import as_dict, perturbation_names, run_sensitivity

    out = Path(args.dir or ".")
    if args.samples < 2 or args.samples > 100_000:
        raise EeaError(f"--samples must be in [2, 100000], got {args.samples}")
    if args.seed < 0 or args.threads < 0:
        raise EeaError("--seed and --threads must be >= 0")
    if args.pass_index is not None and args.pass_index < 1:
        raise EeaError(f"--pass must be at least 1, got {args.pass_index}")
    if (args.dir is None) == (args.random is None):
        raise EeaError("give either a run directory or --random N")
    engine = _engine("auto", args.threads)
    if args.random is not None:
        return _random_sensitivity(args, engine)
    read_checkpoint(out)  # a run directory, undamaged
    passes = None if args.pass_index is None else [args.pass_index]
    spreads = run_sensitivity(out, engine, args.samples, args.seed, passes)
    if args.json:
        doc = {
            "samples": args.samples,
            "seed": args.seed,
            "passes": {str(p): as_dict(rows) for p, rows in spreads.items()},
        }
        print(json.dumps(doc, indent=1))
        return 0
    names = perturbation_names()
    print(
        f"distance SD (m) and SD / |distance| of each pass's controller over {args.samples} "
        "perturbed simulators"
    )
    print(f"{'pass':>4} {'distance':>9}" + "".join(f" {n:>18}" for n in names))
    for p, rows in spreads.items():
        cells = "".join(f" {x.sd:9.4f} ({x.relative:5.1%})" for x in rows)
        print(f"{p:>4} {rows[0].distance:9.3f}{cells}")
    return 0


def _random_sensitivity(args: argparse.Namespace, engine: Engine) -> int:
    """``eea sensitivity --random N``: the robot's defaults judged on random gaits."""
    import numpy as np

    from eea.sensitivity import random_controllers_sensitivity

    if not 1 <= args.random <= 100_000:
        raise EeaError(f"--random must be in [1, 100000], got {args.random}")
    config = load_config(args.config)
    robot = robot_for(config)
    distances, relative = random_controllers_sensitivity(
        robot, engine, args.random, config.exploration.steps, args.samples, args.seed
    )
    best = np.argsort(-distances)[: max(1, args.random // 4)]
    summary = {
        "controllers": args.random,
        "samples": args.samples,
        "seed": args.seed,
        "robot": to_dict(config)["robot"],
        "mean_abs_distance": float(np.abs(distances).mean()),
        "best_quarter_mean_distance": float(distances[best].mean()),
        "median_relative_sd": {k: float(np.median(v)) for k, v in relative.items()},
        "best_quarter_median_relative_sd": {
            k: float(np.median(v[best])) for k, v in relative.items()
        },
    }
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(
        f"{args.random} random controllers, {args.samples} perturbed simulators each: median "
        "distance SD / |distance|"
    )
    print(f"{'controllers':<26}" + "".join(f" {k:>11}" for k in relative))
    for label, key in (
        (f"all (mean |d| {summary['mean_abs_distance']:.2f} m)", "median_relative_sd"),
        (
            f"best quarter ({summary['best_quarter_mean_distance']:.2f} m)",
            "best_quarter_median_relative_sd",
        ),
    ):
        print(f"{label:<26}" + "".join(f" {v:11.1%}" for v in summary[key].values()))
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    """``eea config``: print the (default or given) configuration, resolved."""
    sys.stdout.write(config_toml(load_config(args.config)))
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    """``eea model``: print the robot's MJCF."""
    sys.stdout.write(robot_for(load_config(args.config)).mjcf)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``eea bench``: rollout throughput against the open-loop ceiling, and a pass timed."""
    from eea.bench import as_dicts, format_rows, format_timing, run_bench, time_pass
    from eea.rollout import CEngine, NumpyEngine, default_threads, load_error

    try:
        threads = [int(x) for x in args.threads.split(",")] if args.threads else []
    except ValueError:
        raise EeaError(
            f"--threads must be a comma-separated list of whole numbers, got {args.threads!r}"
        ) from None
    if any(n < 0 for n in threads) or args.repeats < 1:
        raise EeaError("--threads must be >= 0 and --repeats >= 1")
    cores = default_threads()
    threads = [n if n > 0 else cores for n in threads] or sorted({1, cores})
    why = load_error()

    def engines(n: int) -> list[Engine]:
        return ([] if why else [CEngine(n)]) + [NumpyEngine(n)]

    robot = robot_for(Config())
    rows = run_bench(robot, engines, threads, repeats=args.repeats)
    timing = None if args.no_pass else time_pass(robot, engines(max(threads))[0])
    if args.json:
        report = {
            "compiled_engine": why or "available",
            "cores": cores,
            "rows": as_dicts(rows),
            "pass": as_dicts([timing])[0] if timing else None,
        }
        print(json.dumps(report, indent=2))
        return 0
    print("ceiling: mujoco.rollout replaying the same motor commands open loop")
    if why:
        print(f"note: {why}; only the NumPy engine is measured")
    print(format_rows(rows))
    if timing:
        print(format_timing(timing))
    return 0


COMMANDS = {
    "run": cmd_run,
    "resume": cmd_resume,
    "target": cmd_target,
    "replicate": cmd_replicate,
    "report": cmd_report,
    "estimate": cmd_estimate,
    "export": cmd_export,
    "video": cmd_video,
    "compare": cmd_compare,
    "sensitivity": cmd_sensitivity,
    "config": cmd_config,
    "model": cmd_model,
    "bench": cmd_bench,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eea`` command."""
    args = build_parser().parse_args(argv)
    quiet_mujoco_warnings()  # stdout carries data (eea target's JSON): warnings stay off it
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
