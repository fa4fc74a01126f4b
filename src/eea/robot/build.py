"""Building a robot: the quadruped standing at its settled height, or an MJCF file's."""

from __future__ import annotations

import dataclasses
from typing import Any

from eea.robot.mjcf import load_mjcf_robot
from eea.robot.model import Robot
from eea.robot.quadruped import MOTOR_NAMES, SENSOR_NAMES, robot_mjcf, settled_state
from eea.robot.spec import RobotSpec
from eea.robot.start_check import check_start


def build_robot(spec: RobotSpec | None = None, hidden: int = 3) -> Robot:
    """Build the robot: the quadruped standing at its settled height, or an MJCF file's.

    Args:
        spec: the description; ``None`` for the defaults.
        hidden: hidden neurons of the controllers.

    Returns:
        The robot.

    Raises:
        WiringError: for an MJCF robot the network cannot be wired to.
    """
    spec = spec or RobotSpec()
    if spec.mjcf:
        robot = load_mjcf_robot(spec, hidden)
    else:
        robot = Robot(spec=spec, mjcf=robot_mjcf(spec, stand=settled_state(spec)), hidden=hidden)
        if robot.wiring.sensor_names != SENSOR_NAMES or robot.wiring.actuator_names != MOTOR_NAMES:
            raise AssertionError("the quadruped's sensors and motors must be declared in order")
    _, notes = check_start(robot)  # warns of a robot that starts lying on its trunk
    return dataclasses.replace(robot, notes=robot.notes + tuple(notes)) if notes else robot


def robot_for(config: Any) -> Robot:
    """The robot a configuration describes (``[robot]`` and ``[controller] hidden``)."""
    return build_robot(config.robot, config.controller.hidden)
