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


QUADRUPED_TIMESTEP = 0.01
"""The quadruped's physics timestep (s), where ``[robot] timestep`` is 0 (its own)."""

QUADRUPED_ONLY = (
    "torso_half_size",
    "upper_length",
    "lower_length",
    "leg_radius",
    "torso_mass",
    "leg_mass",
    "kp",
    "kv",
    "max_torque",
    "friction",
)
"""The ``[robot]`` fields that describe the built-in quadruped alone."""


@dataclass(frozen=True)
class RobotSpec:
    """Sizes, masses, gains and timestep of the quadruped (the ``[robot]`` section).

    Attributes:
        timestep: physics timestep (s); 0: the robot's own (0.01 s for the quadruped, the
            file's ``<option timestep>`` for an MJCF robot).
        substeps: physics steps per control step.
        torso_half_size: half extents (x, y, z) of the torso box (m).
        upper_length: length of an upper leg, hip to knee (m).
        lower_length: length of a lower leg, knee to foot centre (m).
        leg_radius: capsule radius of every leg part (m).
        torso_mass: default torso mass (kg), body 1.
        leg_mass: default mass of every leg part (kg), bodies 2-9.
        kp: servo stiffness (N m / rad). The paper gives no motor strength; 80 with a
            30 N m limit makes evolved gaits 3-4x less sensitive to tiny mass changes than
            150 / 60 N m, at similar speeds (SPEC §12).
        kv: servo damping (N m s / rad).
        max_torque: torque limit of every motor (N m).
        friction: sliding friction coefficient of the ground contact.
        mjcf: an MJCF file to use instead of the quadruped (absolute, or relative to the
            configuration file it was read from); "" for the built-in quadruped. The
            quadruped's sizes, masses, gains and friction above are then refused where set
            (the file has its own); ``timestep`` and ``substeps`` apply to both.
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
        touch: geoms (a foot) or bodies whose contacts a touch sensor reads, added to eea's
            copy of the model (sensor ``NAME_touch``, a site around the geom or body).
        joint_angles: joints whose angle a sensor reads (``JOINT_angle``, added).
        joint_velocities: joints whose velocity a sensor reads (``JOINT_velocity``, added).
        orientation: a body or site whose up axis, in world coordinates, a sensor reads
            (``up``, 3 inputs in [-1, 1]: the body's tilt); "" for none.
        angular_velocity: a site or body whose angular velocity a gyro reads (``gyro``,
            added; a body gets a site at its origin); "" for none.
        servo_kp: > 0 makes every torque motor on a joint a position servo of this
            stiffness (N m / rad; its force limit the motor's torque range); 0 keeps the
            file's actuators.
        servo_kv: those servos' damping (N m s / rad).
        servo_range: their command range: ``joint`` (the joint's range) or a keyframe of
            the model (its pose +- ``servo_span``, within the joint's range), so that a
            silent network, which commands the middle of the range, holds that pose.
        servo_span: the half-width of a keyframe's command range (rad).
        input_scale: (sensor, factor) pairs: that sensor's inputs are multiplied by the
            factor before they are clipped to [-1, 1] (a joint angle of a wide range: its
            range's middle +- a half of the range divided by the factor spans the input).
        fall_height: the health rule's height: a state whose root body stands lower than
            this share of its height in the start state is a fall (Gymnasium's
            ``healthy_z_range`` lower end, as a share of the start; 0: never by height).
        max_tilt: the health rule's tilt: a state whose root body's up axis leans more
            than this many degrees from the vertical is a fall (180: never by tilt). A
            rollout that falls ends there; the controller is never selected over one that
            does not fall, and its trial is never the champion (docs/spec.md §13).
    """

    timestep: float = 0.0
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
    touch: tuple[str, ...] = ()
    joint_angles: tuple[str, ...] = ()
    joint_velocities: tuple[str, ...] = ()
    orientation: str = ""
    angular_velocity: str = ""
    servo_kp: float = 0.0
    servo_kv: float = 0.0
    servo_range: str = "joint"
    servo_span: float = 0.5
    input_scale: tuple[tuple[str, float], ...] = ()
    fall_height: float = 0.3
    max_tilt: float = 60.0

    def __post_init__(self) -> None:
        """The quadruped's own timestep where 0 says "the robot's own" (an MJCF file keeps 0)."""
        if not self.mjcf and self.timestep == 0:
            object.__setattr__(self, "timestep", QUADRUPED_TIMESTEP)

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
