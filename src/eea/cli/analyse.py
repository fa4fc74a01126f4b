"""``eea estimate``, ``eea sensitivity`` and ``eea bench``: measurements of a run or the engines."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from eea.cli.common import engine_for
from eea.config import Config, load_config, to_dict
from eea.errors import EeaError
from eea.robot.build import robot_for
from eea.rollout import Engine


def cmd_estimate(args: argparse.Namespace) -> int:
    """``eea estimate``: the estimation of one pass re-run on the run's recordings."""
    from eea.runs.runner import read_run
    from eea.study.offline import dumps, estimate_offline, format_estimate

    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise EeaError(f"--seed must be in [0, 2^63 - 1], got {args.seed}")
    if args.threads < 0:
        raise EeaError(f"--threads must be >= 0, got {args.threads}")
    out = Path(args.dir)
    _, meta, _ = read_run(out)
    engine = engine_for(meta["engine"], args.threads, f"this run's engine {meta['engine']!r}")
    result = estimate_offline(
        out, engine, args.pass_index, args.config, args.optimizer, args.seed, args.chain
    )
    print(dumps(result) if args.json else format_estimate(result))
    return 0


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """``eea sensitivity``: the spread of each pass's distance under small perturbations."""
    from eea.runs.checkpoint import read_checkpoint
    from eea.study.sensitivity import as_dict, perturbation_names, run_sensitivity

    out = Path(args.dir or ".")
    if args.samples < 2 or args.samples > 100_000:
        raise EeaError(f"--samples must be in [2, 100000], got {args.samples}")
    if args.seed < 0 or args.threads < 0:
        raise EeaError("--seed and --threads must be >= 0")
    if args.pass_index is not None and args.pass_index < 1:
        raise EeaError(f"--pass must be at least 1, got {args.pass_index}")
    if (args.dir is None) == (args.random is None):
        raise EeaError("give either a run directory or --random N")
    engine = engine_for("auto", args.threads)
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
    from eea.study.sensitivity import random_controllers_sensitivity, random_summary

    if not 1 <= args.random <= 100_000:
        raise EeaError(f"--random must be in [1, 100000], got {args.random}")
    config = load_config(args.config)
    robot = robot_for(config)
    distances, relative = random_controllers_sensitivity(
        robot, engine, args.random, config.exploration.steps, args.samples, args.seed
    )
    robot_section = to_dict(config)["robot"]
    summary = random_summary(distances, relative, args.samples, args.seed, robot_section)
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


def cmd_bench(args: argparse.Namespace) -> int:
    """``eea bench``: rollout throughput against the open-loop ceiling, and a pass timed."""
    from eea.rollout import CEngine, NumpyEngine, default_threads, load_error
    from eea.study.bench import as_dicts, format_rows, format_timing, run_bench, time_pass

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
