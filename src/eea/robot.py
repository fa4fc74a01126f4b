"""The quadruped of Bongard & Lipson (2004), generated as MJCF from a frozen description.

Layout (SPEC §2, "star" variant, as in the paper's Figure 2a): a box torso with four legs
sticking out horizontally to the front (+x), back (-x), left (+y) and right (-y). Each leg
is an upper leg (horizontal capsule) and a lower leg (vertical capsule down to the ground).
Hip and knee axes are horizontal and perpendicular to the leg, so legs swing up and down.

Numbering, fixed everywhere in this package (Table 1 of the paper):

* bodies 1-9: torso, upper legs front/back/left/right, lower legs front/back/left/right;
* motors M1-M4: hips front/back/left/right; M5-M8: knees in the same leg order;
* sensors T1-T4: touch of lower legs front/back/left/right; A1-A4: angles of hips M1-M4.

The robot starts standing: every rollout starts from the keyframe ``stand``, the state
in which the default robot rests on its feet under gravity with zero motor commands
(found once, when the robot is built, by a settling simulation), with zero velocity. Its
joints then sit slightly off 0 (the servos' compliance under the robot's weight, a few
hundredths of a radian).

Joint limits are MuJoCo's soft constraints; at a 0.01 s timestep an impact can push a
joint past its range for a moment, and the angle sensors saturate at [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import mujoco
import numpy as np

from eea.controller import Shape
from eea.parameters import Field, Writes, resolve
from eea.wiring import IN_JOINTPOS, IN_TOUCH, Wiring, WiringError, wire

__all__ = ["WiringError"]

LEGS: tuple[str, ...] = ("front", "back", "left", "right")
"""Leg order used for bodies, motors and sensors."""

BODY_NAMES: tuple[str, ...] = (
    "torso",
    *(f"upper_{leg}" for leg in LEGS),
    *(f"lower_{leg}" for leg in LEGS),
)
"""Bodies 1-9 of Table 1, in order."""

MOTOR_NAMES: tuple[str, ...] = (*(f"hip_{leg}" for leg in LEGS), *(f"knee_{leg}" for leg in LEGS))
"""Motors M1-M8, in order (each drives the joint of the same name)."""

SENSOR_NAMES: tuple[str, ...] = ("T1", "T2", "T3", "T4", "A1", "A2", "A3", "A4")
"""Sensors in the order of the network's inputs and of the lag genes."""

N_BODIES = len(BODY_NAMES)
N_MOTORS = len(MOTOR_NAMES)
N_SENSORS = len(SENSOR_NAMES)
N_TOUCH = 4
ANGLE_SCALE = math.pi / 4
"""Joint range half-width (rad); angle sensors and motor commands are scaled by it."""

# Unit vector along each leg (outwards) and the hinge axis perpendicular to it.
_LEG_DIRECTION = {"front": (1, 0), "back": (-1, 0), "left": (0, 1), "right": (0, -1)}
_LEG_AXIS = {"front": "0 1 0", "back": "0 -1 0", "left": "-1 0 0", "right": "1 0 0"}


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
        root: the body whose subtree is the robot ("": the first body with a free joint).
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


def _f(x: float) -> str:
    return repr(float(x))


def robot_mjcf(spec: RobotSpec, stand: np.ndarray | None = None) -> str:
    """The robot's MJCF.

    Args:
        spec: the robot description.
        stand: (15,) the standing state's qpos, written as keyframe ``stand``; ``None``
            places the feet exactly on the ground with joints at 0 and writes no keyframe.

    Returns:
        The MJCF document as a string.
    """
    hx, hy, hz = spec.torso_half_size
    torso_height = spec.lower_length + spec.leg_radius if stand is None else float(stand[2])
    keyframe = ""
    if stand is not None:
        qpos = " ".join(_f(q) for q in stand)
        keyframe = f"""
  <keyframe>
    <key name="stand" qpos="{qpos}"/>
  </keyframe>"""
    r = spec.leg_radius
    legs = []
    for leg in LEGS:
        dx, dy = _LEG_DIRECTION[leg]
        edge = hx if dx else hy
        hip = (dx * edge, dy * edge)
        tip = (dx * spec.upper_length, dy * spec.upper_length)
        axis = _LEG_AXIS[leg]
        legs.append(f"""
      <body name="upper_{leg}" pos="{_f(hip[0])} {_f(hip[1])} 0">
        <joint name="hip_{leg}" axis="{axis}"/>
        <geom name="upper_{leg}" type="capsule" mass="{_f(spec.leg_mass)}"
              fromto="0 0 0 {_f(tip[0])} {_f(tip[1])} 0"/>
        <body name="lower_{leg}" pos="{_f(tip[0])} {_f(tip[1])} 0">
          <joint name="knee_{leg}" axis="{axis}"/>
          <geom name="lower_{leg}" type="capsule" mass="{_f(spec.leg_mass)}"
                fromto="0 0 0 0 0 {_f(-spec.lower_length)}"/>
          <site name="touch_{leg}" type="capsule" size="{_f(r * 1.1)}"
                fromto="0 0 0 0 0 {_f(-spec.lower_length)}"/>
        </body>
      </body>""")
    motors = "\n".join(
        f'    <position name="{m}" joint="{m}" kp="{_f(spec.kp)}" kv="{_f(spec.kv)}"'
        f' ctrlrange="{_f(-ANGLE_SCALE)} {_f(ANGLE_SCALE)}"'
        f' forcerange="{_f(-spec.max_torque)} {_f(spec.max_torque)}"/>'
        for m in MOTOR_NAMES
    )
    touch = "\n".join(
        f'    <touch name="{s}" site="touch_{leg}"/>' for s, leg in zip(SENSOR_NAMES[:4], LEGS)
    )
    angle = "\n".join(
        f'    <jointpos name="{s}" joint="hip_{leg}"/>' for s, leg in zip(SENSOR_NAMES[4:], LEGS)
    )
    return f"""<mujoco model="eea_quadruped">
  <!-- Generated by eea.robot from RobotSpec: {spec} -->
  <compiler angle="radian"/>
  <option timestep="{_f(spec.timestep)}" integrator="implicitfast"/>
  <default>
    <joint type="hinge" limited="true" range="{_f(-ANGLE_SCALE)} {_f(ANGLE_SCALE)}"/>
    <geom contype="2" conaffinity="1" size="{_f(r)}" friction="{_f(spec.friction)} 0.005 0.0001"/>
    <position ctrllimited="true" forcelimited="true"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" contype="1" conaffinity="1"/>
    <light pos="0 0 3" dir="0 0 -1"/>
    <body name="torso" pos="0 0 {_f(torso_height)}">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="{_f(hx)} {_f(hy)} {_f(hz)}" mass="{_f(spec.torso_mass)}"/>
      {"".join(legs)}
    </body>
  </worldbody>
  <actuator>
{motors}
  </actuator>
  <sensor>
{touch}
{angle}
  </sensor>{keyframe}
</mujoco>
"""


SETTLE_STEPS = 3000
"""Physics steps of the settling simulation that finds a robot's resting start state."""


def settled_state(spec: RobotSpec, steps: int = SETTLE_STEPS) -> np.ndarray:
    """Qpos (15,) of the default robot at rest on its feet with zero motor commands.

    Args:
        spec: the robot description.
        steps: physics steps of the settling simulation, from feet just on the ground.

    Returns:
        The settled qpos, with the torso moved back over the origin.
    """
    model = mujoco.MjModel.from_xml_string(robot_mjcf(spec))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=steps)
    qpos = data.qpos.copy()
    qpos[:2] = 0.0
    return qpos


@dataclass(frozen=True)
class Robot:
    """A compiled robot with its names resolved to integer indices once.

    Attributes:
        spec: the description it was built from.
        mjcf: its MJCF document (self-contained: the start state is a keyframe).
        hidden: hidden neurons of its controllers (``[controller] hidden``).
        start_key: the name of the keyframe every rollout starts from.
    """

    spec: RobotSpec
    mjcf: str
    hidden: int = 3
    start_key: str = "stand"

    @cached_property
    def model(self) -> mujoco.MjModel:
        """The compiled default model (do not modify: copy it)."""
        return mujoco.MjModel.from_xml_string(self.mjcf)

    @cached_property
    def builtin(self) -> bool:
        """Whether this is the paper's quadruped (Table 1's numbering applies)."""
        return not self.spec.mjcf

    @cached_property
    def wiring(self) -> Wiring:
        """The network's inputs and outputs and the recorded centre of mass."""
        s = self.spec
        return wire(self.model, s.sensors, s.actuators, s.root, s.forward, s.scales)

    @property
    def forward(self) -> tuple[int, float]:
        """(axis, sign) of the forward direction."""
        return self.wiring.axis, self.wiring.sign

    @cached_property
    def shape(self) -> Shape:
        """The controller's sizes: inputs, hidden neurons, outputs."""
        return Shape(self.wiring.n_inputs, self.hidden, self.wiring.n_outputs)

    @cached_property
    def mass_bodies(self) -> tuple[str, ...]:
        """The bodies whose masses are unknown by default.

        Table 1's 1-9 for the quadruped; every body with mass, in file order, otherwise.
        """
        if self.builtin:
            return BODY_NAMES
        m = self.model
        return tuple(
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
            for b in range(1, m.nbody)
            if m.body_mass[b] > 0.0
        )

    @cached_property
    def mass_fields(self) -> tuple[Field, ...]:
        """The body-mass fields of `mass_bodies`: the default simulator table."""
        return tuple(Field("body_mass", b) for b in self.mass_bodies)

    def writes(self, fields: tuple[Field, ...]) -> Writes:
        """A field table resolved against the model (cached per table)."""
        cache = self.__dict__.setdefault("_writes", {})
        if fields not in cache:
            cache[fields] = resolve(self.model, fields)
        return cache[fields]

    @cached_property
    def body_ids(self) -> np.ndarray:
        """MuJoCo body ids of `mass_bodies` (Table 1 order for the quadruped), shape (b,)."""
        return np.array([self.model.body(n).id for n in self.mass_bodies], dtype=np.intp)

    @cached_property
    def touch_adr(self) -> np.ndarray:
        """Sensordata addresses of the touch inputs (T1-T4 of the quadruped), shape (t,)."""
        w = self.wiring
        return w.in_adr[w.in_kind == IN_TOUCH].astype(np.intp)

    @cached_property
    def hip_qpos(self) -> np.ndarray:
        """Qpos addresses of the jointpos inputs (the hips M1-M4 of the quadruped)."""
        w = self.wiring
        return w.in_adr[w.in_kind == IN_JOINTPOS].astype(np.intp)

    @cached_property
    def stand_key(self) -> int:
        """Id of the keyframe every rollout starts from."""
        return int(self.model.key(self.start_key).id)

    @property
    def default_masses(self) -> np.ndarray:
        """Default masses of `mass_bodies` (kg), shape (b,)."""
        if self.builtin:
            return self.spec.default_masses
        return self.model.body_mass[self.body_ids].copy()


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
        from eea.mjcf_robot import load_mjcf_robot

        return load_mjcf_robot(spec, hidden)
    robot = Robot(spec=spec, mjcf=robot_mjcf(spec, stand=settled_state(spec)), hidden=hidden)
    if robot.wiring.sensor_names != SENSOR_NAMES or robot.wiring.actuator_names != MOTOR_NAMES:
        raise AssertionError("the quadruped's sensors and motors must be declared in order")
    return robot


def robot_for(config: Any) -> Robot:
    """The robot a configuration describes (``[robot]`` and ``[controller] hidden``)."""
    return build_robot(config.robot, config.controller.hidden)
