"""What a robot is made of: the ``[robot]`` section as a frozen description.

`RobotSpec` describes the built-in quadruped (sizes, masses, gains, timestep) and, for a
robot from an MJCF file, which file, which of its sensors and actuators the network
uses, where it starts and which way is forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SETTLE_STEPS = 3000
"""Physics steps of the settling simulation that finds a robot's resting start state."""


@dataclass(frozen=True)
class RobotSpec:
    """Sizes, masses, gains and timestep of the quadruped (the ``[robot]`` section).

    Attributes:
        timestep: physics timestep (s).
        substeps: physics steps per control step.
        torso_half_size: half extents (x, y, z) of the torso box (m).
        upper_length: length of an upper leg, hip to knee (m).
        lower_length: length of a lower leg, knee to foot centre (m).
        leg_radius: capsule radius of every leg part (m).
        torso_mass: default torso mass (kg), body 1.
        leg_mass: default mass of every leg part (kg), bodies 2-9.
        kp: servo stiffness (N m / rad). The paper gives no motor strength; 80 with a
            30 N m limit makes evolved gaits 3-4x less sensitive to tiny mass changes than
            eea 0.1's 150 / 60 N m, at similar speeds (SPEC §12).
        kv: servo damping (N m s / rad).
        max_torque: torque limit of every motor (N m).
        friction: sliding friction coefficient of the ground contact.
        mjcf: an MJCF file to use instead of the quadruped (absolute, or relative to the
            configuration file it was read from); "" for the built-in quadruped. The
            quadruped's sizes, masses, gains, timestep and friction above are then unused
            (the file has its own); ``substeps`` applies to both.
        sensors: the sensors the network reads, in input order (empty: all, file order).
        actuators: the actuators it drives, in output order (empty: all, file order).
        start: ``settle`` (the state the robot rests in with zero commands after
            `SETTLE_STEPS` physics steps) or the name of a keyframe of the file.
        forward: the direction of the fitness: ``x``, ``y``, ``z``, ``-x``, ``-y``, ``-z``.
        root: the body whose subtree is the robot ("": the first body with a free joint,
            else the worldbody's first child with joints in its subtree).
        jointvel_scale: factor on ``jointvel`` sensors (rad/s or m/s to network units).
        framepos_scale: factor on ``framepos`` sensors (m).
        accelerometer_scale: factor on ``accelerometer`` sensors (m/s^2).
        gyro_scale: factor on ``gyro`` sensors (rad/s).
    """

    timestep: float = 0.01
    substeps: int = 1
    torso_half_size: tuple[float, float, float] = (0.2, 0.2, 0.05)
    upper_length: float = 0.25
    lower_length: float = 0.25
    leg_radius: float = 0.04
    torso_mass: float = 5.0
    leg_mass: float = 1.0
    kp: float = 80.0
    kv: float = 5.0
    max_torque: float = 30.0
    friction: float = 1.0
    mjcf: str = ""
    sensors: tuple[str, ...] = ()
    actuators: tuple[str, ...] = ()
    start: str = "settle"
    forward: str = "x"
    root: str = ""
    jointvel_scale: float = 0.1
    framepos_scale: float = 1.0
    accelerometer_scale: float = 0.05
    gyro_scale: float = 0.2

    @property
    def scales(self) -> dict[str, float]:
        """The factor of each scaled sensor kind."""
        return {
            "jointvel": self.jointvel_scale,
            "framepos": self.framepos_scale,
            "accelerometer": self.accelerometer_scale,
            "gyro": self.gyro_scale,
        }

    @property
    def default_masses(self) -> np.ndarray:
        """Default masses of bodies 1-9 (kg), shape (9,)."""
        return np.array([self.torso_mass] + [self.leg_mass] * 8, dtype=np.float64)


def fmt(x: float) -> str:
    """A number as MJCF text at full precision (``repr`` of the float)."""
    return repr(float(x))
