"""Layer 1, the robot: what is simulated, and what a simulator may change in it.

The quadruped of the paper (`eea.robot.quadruped`) or any MJCF robot (`eea.robot.mjcf`),
compiled into a `Robot` with its names resolved to indices once (`eea.robot.model`); how
the network meets the model (`eea.robot.wiring`); the network's sizes and genome layout
(`eea.robot.controller`); the parameter kinds a simulator may change
(`eea.robot.parameters`); simulators and the estimation's genome coding
(`eea.robot.simparams`).

May import: `eea.errors`, MuJoCo and NumPy. Nothing of eea above it.
"""

from __future__ import annotations

from eea.robot.build import build_robot, robot_for
from eea.robot.model import Robot
from eea.robot.spec import RobotSpec

__all__ = ["Robot", "RobotSpec", "build_robot", "robot_for"]
