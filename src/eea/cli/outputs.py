"""``eea export``, ``eea video``, ``eea config`` and ``eea model``: files to look at or load."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco

from eea.config import config_toml, load_config, preset_config
from eea.cycle.problem import Problem
from eea.errors import EeaError
from eea.robot.start_check import start_report


def cmd_export(args: argparse.Namespace) -> int:
    """``eea export``: the estimated simulator of a pass as MJCF."""
    from eea.outputs.export import export_pass
    from eea.runs.store import atomic_write

    target = Path(args.out)
    if not target.parent.is_dir():
        raise EeaError(f"--out {args.out!r}: directory {str(target.parent)!r} does not exist")
    if target.is_dir():
        raise EeaError(f"--out {args.out!r} is a directory; give a file name")
    if args.controller:
        from eea.outputs.controller_file import controller_json

        document, p = controller_json(Path(args.dir), args.pass_index)
        atomic_write(target, document.encode())
        print(f"pass {p}'s controller written to {target}", file=sys.stderr)
        return 0
    document, p = export_pass(Path(args.dir), args.pass_index)
    atomic_write(target, document.encode())
    print(f"pass {p}'s estimated simulator written to {target}", file=sys.stderr)
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    """``eea video``: render a pass's controller to MP4."""
    from eea.outputs.video import make_video
    from eea.runs.store import read_passes

    out = Path(args.dir)
    if not (out / "passes.csv").exists():
        raise EeaError(f"{args.dir!r} is not a run directory (no passes.csv)")
    p = args.pass_index or len(read_passes(out))
    target = Path(args.out) if args.out else out / f"video_pass_{p:03d}.mp4"
    if not target.parent.is_dir():
        raise EeaError(f"--out {str(target)!r}: directory {str(target.parent)!r} does not exist")
    views = "simulator and target" if args.side_by_side else "simulator"
    print(f"eea: rendering pass {p} ({views}) into {target} ...", file=sys.stderr, flush=True)
    started = time.monotonic()
    frames = make_video(out, p, target, args.side_by_side)
    took = time.monotonic() - started
    print(f"{frames} frames written to {target} in {took:.0f} s", file=sys.stderr)
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    """``eea config``: print the (default or given) configuration, resolved."""
    sys.stdout.write(config_toml(preset_config(args.preset, args.config)))
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    """``eea model``: print the robot's MJCF (stdout); its start and fitness (stderr)."""
    problem = Problem.build(load_config(args.config))
    robot = problem.robot
    sys.stdout.write(robot.mjcf)
    for note in problem.notes:
        print(f"eea: warning: {note}", file=sys.stderr)
    print(f"eea: {start_report(robot).line()}", file=sys.stderr)
    w = robot.wiring
    body = mujoco.mj_id2name(robot.model, mujoco.mjtObj.mjOBJ_BODY, w.root) or f"body {w.root}"
    direction = ("-" if w.sign < 0 else "+") + "xyz"[w.axis]
    print(
        f"eea: fitness: the {direction} displacement of the centre of mass of body {body!r} "
        "and everything attached to it",
        file=sys.stderr,
    )
    return 0
