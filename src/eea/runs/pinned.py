"""A run pinned to its robot: the model it ran is kept in its directory and used again.

A run writes the MJCF it simulates (`eea.robot.model.Robot.mjcf`: self-contained, its
start keyframe in it) to ``DIR/robot.xml`` and its SHA-256 to run.json, before its first
pass. ``eea resume``, ``export``, ``report``, ``video``, ``estimate`` and ``sensitivity``
build the run's robot from that copy, not from the file its configuration names, which
may have changed since: the run goes on, and is read, with the robot it ran. A copy that
is damaged is refused in one line; a run whose copy is gone is used only while the file
at the recorded path still builds the same robot, and refused in one line otherwise. A run
made before runs were pinned (no copy, no digest) is built from its configuration, as it
always was.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from eea.config import Config
from eea.cycle.problem import Problem
from eea.errors import RunDirError
from eea.robot.build import robot_for
from eea.robot.mjcf import START_KEY
from eea.robot.model import Robot
from eea.runs.store import atomic_write

MODEL = "robot.xml"
"""The run directory's copy of the robot's model."""
META = "run.json"


def digest(text: str) -> str:
    """The SHA-256 of a model's text."""
    return hashlib.sha256(text.encode()).hexdigest()


def pin_robot(out: Path, robot: Robot) -> dict[str, str]:
    """Write the robot's model into the run directory; what run.json records of it."""
    atomic_write(out / MODEL, robot.mjcf.encode())
    return {"model": MODEL, "sha256": digest(robot.mjcf)}


def _start_key(config: Config) -> str:
    spec = config.robot
    if not spec.mjcf:
        return "stand"
    return START_KEY if spec.start == "settle" else spec.start


def run_robot(out: Path, config: Config, meta: dict[str, Any] | None = None) -> Robot:
    """The robot a run ran: from its copy, or, for a run that has none, its configuration.

    Args:
        out: the run directory.
        config: its configuration (as recorded).
        meta: its run.json (None: read it).

    Raises:
        RunDirError: one line, for a copy that is damaged, or a copy that is gone where the
            file the configuration names no longer builds the robot the run ran.
    """
    if meta is None:
        try:
            meta = json.loads((out / META).read_text())
        except (OSError, ValueError):
            meta = {}
    pinned = meta.get("robot") if isinstance(meta, dict) else None
    if not isinstance(pinned, dict) or "sha256" not in pinned:
        return robot_for(config)  # a run made before runs were pinned
    copy = out / str(pinned.get("model", MODEL))
    if copy.is_file():
        text = copy.read_text()
        if digest(text) != pinned["sha256"]:
            raise RunDirError(
                f"{str(copy)!r} is not the model this run ran (its SHA-256 differs from "
                "run.json's): the run directory is damaged"
            )
        spec, hidden = config.robot, config.controller.hidden
        return Robot(spec, text, hidden, _start_key(config))
    robot = robot_for(config)
    if digest(robot.mjcf) != pinned["sha256"]:
        where = config.robot.mjcf or "the built-in quadruped"
        raise RunDirError(
            f"{str(copy)!r} is gone and {where!r} no longer builds the robot this run ran "
            "(its model changed): restore the run's copy, or the file as it was"
        )
    return robot


def file_changed(out: Path, config: Config, meta: dict[str, Any]) -> bool:
    """Whether the file a pinned run's configuration names no longer builds its robot.

    False for a run that is not pinned, or whose file cannot be built any more (then only
    the copy tells what the run ran, and it is what is used).
    """
    pinned = meta.get("robot")
    if not isinstance(pinned, dict) or "sha256" not in pinned:
        return False
    try:
        return digest(robot_for(config).mjcf) != pinned["sha256"]
    except ValueError:  # ConfigError and WiringError among them: the file is gone or broken
        return True


def run_problem(out: Path, config: Config, meta: dict[str, Any] | None = None) -> Problem:
    """The run's configuration resolved on the robot it ran (`run_robot`)."""
    return Problem.build(config, run_robot(out, config, meta))
