"""A compiled robot: its MJCF, its model, and its names resolved to indices once."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import cached_property

import mujoco
import numpy as np

from eea.robot.controller import Shape
from eea.robot.health import Health, health_rule
from eea.robot.parameters import Field
from eea.robot.quadruped import BODY_NAMES
from eea.robot.spec import RobotSpec
from eea.robot.wiring import IN_JOINTPOS, IN_TOUCH, Wiring, wire
from eea.robot.writes import Writes, resolve


@dataclass(frozen=True)
class Robot:
    """A compiled robot with its names resolved to integer indices once.

    Attributes:
        spec: the description it was built from.
        mjcf: its MJCF document (self-contained: the start state is a keyframe).
        hidden: hidden neurons of its controllers (``[controller] hidden``).
        start_key: the name of the keyframe every rollout starts from.
        notes: one-line warnings about the model as eea made it (`eea.robot.declared`).
        stuck: (sensor name, value) of each wired sensor whose inputs deliver that one
            value at every step (a damaged robot's stuck sensor; both engines honour it).
    """

    spec: RobotSpec
    mjcf: str
    hidden: int = 3
    start_key: str = "stand"
    notes: tuple[str, ...] = ()
    stuck: tuple[tuple[str, float], ...] = ()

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
        return wire(
            self.model, s.sensors, s.actuators, s.root, s.forward, s.scales, dict(s.input_scale)
        )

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

    @cached_property
    def health(self) -> Health:
        """The health rule (``[robot] fall_height``, ``max_tilt``) on this robot's start."""
        s = self.spec
        return health_rule(self.model, self.start_qpos, self.wiring.root, s.fall_height, s.max_tilt)

    def with_stuck(self, stuck: tuple[tuple[str, float], ...]) -> Robot:
        """This robot with those sensors stuck (`stuck`), sharing its compiled model.

        Everything cached but `held` depends on the MJCF alone, so the copy takes it over
        instead of compiling the model again (a target trial, a pass, a diagnosis makes one).
        """
        robot = replace(self, stuck=stuck)
        own = {f.name for f in fields(self)} | {"held"}  # the fields themselves, and `held`
        robot.__dict__.update({k: v for k, v in self.__dict__.items() if k not in own})
        return robot

    @cached_property
    def held(self) -> np.ndarray | None:
        """(inputs,) each network input's stuck value (NaN: free), or None where none sticks.

        Raises:
            ValueError: for a sensor `stuck` names that the network does not read.
        """
        if not self.stuck:
            return None
        w = self.wiring
        held = np.full(w.n_inputs, np.nan)
        for name, value in self.stuck:
            if name not in w.sensor_names:
                raise ValueError(f"sensor {name!r} is not read by the network")
            held[w.in_sensor == w.sensor_names.index(name)] = value
        return held

    @property
    def start_qpos(self) -> np.ndarray:
        """(nq,) the positions of that keyframe (a copy), where unrecorded starts begin."""
        return self.model.key_qpos[self.stand_key].copy()

    @property
    def default_masses(self) -> np.ndarray:
        """Default masses of `mass_bodies` (kg), shape (b,)."""
        if self.builtin:
            return self.spec.default_masses
        return self.model.body_mass[self.body_ids].copy()
