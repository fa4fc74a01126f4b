"""``eea run``, ``eea resume`` and ``eea target``: a run against its target."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from eea.cli.common import engine_for, resolve_config, stopped, trial_failed, write_failed
from eea.cli.display import Display
from eea.config import load_config
from eea.errors import EeaError, Stopped, WriteError
from eea.robot.build import robot_for
from eea.rollout import Engine
from eea.runs.runner import ResumeInfo, TargetChoice, resume_run, start_run
from eea.runs.target_program import (
    TrialError,
    check_command,
    parse_request,
    recording_json,
    request_trial,
)
from eea.runs.targets import SimulatedTarget, load_target


def cmd_run(args: argparse.Namespace) -> int:
    """``eea run``: the cycle against a target, written to a run directory."""
    config = resolve_config(args)
    if args.target_cmd is not None:
        if args.target is not None:
            raise EeaError("give either --target or --target-cmd, not both")
        check_command(args.target_cmd)  # before anything is written
        choice = TargetChoice(command=args.target_cmd)
    else:
        choice = TargetChoice(spec=load_target(args.target or "paper", config.estimation.max_lag))
    source = f"--engine {args.engine}" if args.engine else ""
    engine = engine_for(config.run.engine, config.run.threads, source)
    display = Display(sys.stderr, config.run.passes, args.quiet)
    try:
        out = start_run(
            args.out, config, choice, engine, display.progress, display.finished, display.started
        )
    except TrialError as err:
        raise trial_failed(err, Path(args.out)) from None
    except WriteError as err:
        raise write_failed(err, Path(args.out)) from None
    except (KeyboardInterrupt, Stopped) as err:
        return stopped(err, Path(args.out))
    if not args.quiet:
        print(f"run written to {out}", file=sys.stderr)
        _summary(out)
    return 0


def _summary(out: Path) -> None:
    from eea.outputs.summary import run_summary

    for line in run_summary(out):
        print(f"  {line}", file=sys.stderr)


def cmd_resume(args: argparse.Namespace) -> int:
    """``eea resume``: continue a stopped run."""
    out = Path(args.dir)
    display = Display(sys.stderr, 0, args.quiet)

    def found(info: ResumeInfo) -> None:
        display.passes = info.config.run.passes
        if not args.quiet:
            extra = f"; removed {len(info.cleaned)} partial writes" if info.cleaned else ""
            print(
                f"resuming {out}: {info.passes_done} passes done, {info.trials_in_ledger} "
                f"target trials in the ledger, engine {info.engine}{extra}",
                file=sys.stderr,
            )
        if info.model_changed:  # a note even with --quiet: the file is not what runs
            print(
                f"note: the robot file of {out} has changed since the run began; it goes on "
                f"with the model it ran ({out / 'robot.xml'})",
                file=sys.stderr,
            )
        if info.changed:  # a note even with --quiet: the numbers from here on may differ
            was = ", ".join(f"{k} {a} (now {b})" for k, (a, b) in info.changed.items())
            print(
                f"note: {out} was started with {was}; its further passes may differ in "
                "the last digits from an uninterrupted run's",
                file=sys.stderr,
            )

    def engine(name: str, threads: int) -> Engine:
        if args.engine:
            return engine_for(name, threads, f"--engine {args.engine}")
        return engine_for(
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
            args.passes,
        )
    except TrialError as err:
        raise trial_failed(err, out) from None
    except WriteError as err:
        raise write_failed(err, out) from None
    except (KeyboardInterrupt, Stopped) as err:
        return stopped(err, out)
    if not args.quiet:
        print(f"run complete: {state.passes_done} passes in {out}", file=sys.stderr)
        _summary(out)
    return 0


def cmd_target(args: argparse.Namespace) -> int:
    """``eea target``: answer one trial request (stdin) with a recording (stdout)."""
    config = load_config(args.config)
    spec = load_target(args.target, config.estimation.max_lag)
    robot = robot_for(config)
    try:
        request = json.loads(sys.stdin.read())
    except ValueError as err:
        raise EeaError(f"the trial request is not valid JSON: {err}") from None
    controller, steps = parse_request(request, robot.shape)
    target = SimulatedTarget(robot, spec, engine_for(config.run.engine, 1))
    target.trials = request_trial(request) - 1  # a noisy target draws this trial's noise
    json.dump(recording_json(target.trial(controller, steps)), sys.stdout)
    sys.stdout.write("\n")
    return 0
