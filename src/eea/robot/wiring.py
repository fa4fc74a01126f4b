"""How the network meets the model: its input channels, its motors, the centre of mass.

The controller reads the model's ``<sensor>`` entries named in ``[robot] sensors`` (all,
in file order, when the list is empty) and drives the actuators of ``[robot] actuators``
(all, in file order). What each sensor kind delivers to the network at control step t
(docs/spec.md §3 and §4):

=================  =======================================================================
kind               network input
=================  =======================================================================
``touch``          1 where the contact force is positive, else 0
``jointpos``       the joint's position of the current state, its range mapped onto
                   [-1, 1] and clipped (a joint without a range is refused)
``jointvel``       value x ``[robot] jointvel_scale``, clipped to [-1, 1]
``framepos``       each of the 3 coordinates x ``[robot] framepos_scale``, clipped
``accelerometer``  each of the 3 components x ``[robot] accelerometer_scale``, clipped
``gyro``           each of the 3 components x ``[robot] gyro_scale``, clipped
``framezaxis``     each of the 3 components of the body's up axis (in [-1, 1] as it is)
``framequat``      each of the 4 components of the body's orientation quaternion
=================  =======================================================================

``[robot] input_scale`` multiplies a named sensor's inputs by a factor before they are
clipped (a ``jointpos`` input: its range's middle +- half the range / factor spans [-1, 1]).

Every kind but ``jointpos`` is read from the sensor values MuJoCo computed during the
previous physics step (from the initial state at t = 0), as the quadruped's touch
sensors always were: MuJoCo computes sensors inside a step, before the controller of the
next step runs. A sensor of dimension d gives d consecutive inputs; its lag delays all of
them. A motor neuron's value m in [-1, 1] becomes the control ``centre + m * half`` of
its actuator's ``ctrlrange`` (an actuator without a control range is refused).

The forward distance is the displacement of the centre of mass of the subtree of
``[robot] root`` (default: the first body with a free joint) along ``[robot] forward``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from eea.errors import ConfigError

# Input codes (mirrored in rollout/_fastloop.c).
IN_TOUCH = 0
IN_JOINTPOS = 1
IN_SCALED = 2

SENSOR_KINDS: dict[int, str] = {
    int(mujoco.mjtSensor.mjSENS_TOUCH): "touch",
    int(mujoco.mjtSensor.mjSENS_JOINTPOS): "jointpos",
    int(mujoco.mjtSensor.mjSENS_JOINTVEL): "jointvel",
    int(mujoco.mjtSensor.mjSENS_FRAMEPOS): "framepos",
    int(mujoco.mjtSensor.mjSENS_ACCELEROMETER): "accelerometer",
    int(mujoco.mjtSensor.mjSENS_GYRO): "gyro",
    int(mujoco.mjtSensor.mjSENS_FRAMEZAXIS): "framezaxis",
    int(mujoco.mjtSensor.mjSENS_FRAMEQUAT): "framequat",
}
"""Supported sensor kinds by MuJoCo sensor type."""

FORWARDS = ("x", "y", "z", "-x", "-y", "-z")
"""Allowed ``[robot] forward`` directions."""


class WiringError(ConfigError, ValueError):
    """A robot description the network cannot be wired to (one line, naming the field)."""


@dataclass(frozen=True)
class Wiring:
    """The resolved connection between a model and its network.

    Attributes:
        sensor_names: (s,) wired sensors, in input order (one lag each).
        in_kind: (c,) int32 input code of each network input (``IN_*``).
        in_adr: (c,) int32 sensordata address, or qpos address for ``jointpos``.
        in_sensor: (c,) int32 the wired sensor each input belongs to.
        in_offset: (c,) float the centre of a ``jointpos`` input's range (else 0).
        in_scale: (c,) float the half-width of a ``jointpos`` range, or the factor of a
            scaled input (unused for touch).
        actuator_names: (a,) driven actuators, in output order.
        act_id: (a,) int32 their actuator ids.
        act_centre: (a,) the middle of each control range.
        act_half: (a,) the half-width of each control range.
        root: the body whose subtree's centre of mass is recorded.
        axis: 0, 1 or 2, the forward coordinate.
        sign: +1 or -1, the forward direction along it.
    """

    sensor_names: tuple[str, ...]
    in_kind: np.ndarray
    in_adr: np.ndarray
    in_sensor: np.ndarray
    in_offset: np.ndarray
    in_scale: np.ndarray
    actuator_names: tuple[str, ...]
    act_id: np.ndarray
    act_centre: np.ndarray
    act_half: np.ndarray
    root: int
    axis: int
    sign: float

    @property
    def n_inputs(self) -> int:
        """Network inputs (sensor channels)."""
        return len(self.in_kind)

    @property
    def n_outputs(self) -> int:
        """Motor neurons (actuators)."""
        return len(self.act_id)

    @property
    def n_sensors(self) -> int:
        """Wired sensors (one lag each)."""
        return len(self.sensor_names)


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or "" for i in range(count)]


def _select(
    model: mujoco.MjModel, obj: mujoco.mjtObj, wanted: tuple[str, ...], what: str
) -> tuple[list[int], list[str]]:
    """Ids and names of the wanted sensors or actuators (all, in file order, if none).

    Raises:
        WiringError: for a name the model lacks, or a model with none at all.
    """
    count = model.nsensor if what == "sensor" else model.nu
    field = f"config [robot] {what}s"
    if wanted:
        ids = [mujoco.mj_name2id(model, obj, n) for n in wanted]
        for name, i in zip(wanted, ids):
            if i < 0:
                raise WiringError(f"{field}: no {what} named {name!r} in the model")
    else:
        ids = list(range(count))
    if not ids:
        tag = "<sensor>" if what == "sensor" else "<actuator>"
        raise WiringError(
            f"{field}: the model has no {tag} to {'read' if what == 'sensor' else 'drive'}"
        )
    every = _names(model, obj, count)
    return ids, [every[i] or f"{what}{i}" for i in ids]


def default_root(model: mujoco.MjModel) -> int:
    """The body whose subtree is the robot when ``[robot] root`` names none.

    The first body with a free joint; else, for a robot whose root slides and hinges (a
    planar walker), the worldbody's first child whose subtree has joints.

    Raises:
        WiringError: for a model with no joints at all.
    """
    for j in range(model.njnt):
        if int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_FREE):
            return int(model.jnt_bodyid[j])
    jointed = {int(model.jnt_bodyid[j]) for j in range(model.njnt)}
    for b in range(1, model.nbody):
        if int(model.body_parentid[b]) != 0:
            continue
        subtree = {c for c in range(b, model.nbody) if int(model.body_rootid[c]) == b}
        if subtree & jointed:
            return b
    raise WiringError(
        "config [robot] root: the model has no joints, so no body that moves; name the "
        "body whose subtree is the robot"
    )


def wire(
    model: mujoco.MjModel,
    sensors: tuple[str, ...] = (),
    actuators: tuple[str, ...] = (),
    root: str = "",
    forward: str = "x",
    scales: dict[str, float] | None = None,
    factors: dict[str, float] | None = None,
) -> Wiring:
    """Resolve a robot description against its model.

    Args:
        model: the compiled model.
        sensors: sensor names in input order (empty: all, in file order).
        actuators: actuator names in output order (empty: all, in file order).
        root: the body whose subtree is the robot ("": the first with a free joint).
        forward: the forward direction, one of `FORWARDS`.
        scales: factor of each scaled kind (jointvel, framepos, accelerometer, gyro).
        factors: a further factor on the inputs of named sensors (``[robot] input_scale``).

    Raises:
        WiringError: one line naming the ``[robot]`` field and what is wrong.
    """
    scales, factors = scales or {}, factors or {}
    sensor_ids, names = _select(model, mujoco.mjtObj.mjOBJ_SENSOR, sensors, "sensor")
    unknown = [n for n in factors if n not in names]
    if unknown:
        raise WiringError(
            f"config [robot] input_scale: no wired sensor named {unknown[0]!r}; the network "
            f"reads {', '.join(names)}"
        )
    kind, adr, owner, offset, scale = [], [], [], [], []
    for s, (name, sid) in enumerate(zip(names, sensor_ids)):
        stype = int(model.sensor_type[sid])
        label = SENSOR_KINDS.get(stype)
        if label is None:
            raise WiringError(
                f"config [robot] sensors: sensor {name!r} is of an unsupported kind; "
                f"supported: {', '.join(SENSOR_KINDS.values())}"
            )
        if label == "jointpos":
            j = int(model.sensor_objid[sid])
            scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
            if int(model.jnt_type[j]) not in scalar:
                raise WiringError(
                    f"config [robot] sensors: jointpos sensor {name!r} must read a hinge or slide"
                )
            lo, hi = (float(v) for v in model.jnt_range[j])
            if not model.jnt_limited[j] or not hi > lo:
                raise WiringError(
                    f"config [robot] sensors: jointpos sensor {name!r} reads a joint without "
                    f"a range to map onto [-1, 1]"
                )
            kind.append(IN_JOINTPOS)
            adr.append(int(model.jnt_qposadr[j]))
            owner.append(s)
            offset.append((lo + hi) / 2)
            scale.append((hi - lo) / 2 / factors.get(name, 1.0))
            continue
        dim = int(model.sensor_dim[sid])
        for k in range(dim):
            kind.append(IN_TOUCH if label == "touch" else IN_SCALED)
            adr.append(int(model.sensor_adr[sid]) + k)
            owner.append(s)
            offset.append(0.0)
            factor = factors.get(name, 1.0)
            scale.append(1.0 if label == "touch" else float(scales.get(label, 1.0)) * factor)
    act_ids, act_names = _select(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuators, "actuator")
    ids, centre, half = [], [], []
    for name, aid in zip(act_names, act_ids):
        lo, hi = (float(v) for v in model.actuator_ctrlrange[aid])
        if not model.actuator_ctrllimited[aid] or not hi > lo:
            raise WiringError(
                f"config [robot] actuators: actuator {name!r} has no ctrlrange to map the "
                f"network's [-1, 1] onto"
            )
        ids.append(aid)
        centre.append((lo + hi) / 2)
        half.append((hi - lo) / 2)
    if len(set(ids)) != len(ids):
        raise WiringError("config [robot] actuators: an actuator is listed twice")
    if root:
        rid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
        if rid < 1:
            raise WiringError(f"config [robot] root: no body named {root!r} in the model")
    else:
        rid = default_root(model)
    if forward not in FORWARDS:
        raise WiringError(f"config [robot] forward must be one of {', '.join(FORWARDS)}")
    i32 = lambda v: np.array(v, dtype=np.int32)  # noqa: E731
    return Wiring(
        sensor_names=tuple(names),
        in_kind=i32(kind),
        in_adr=i32(adr),
        in_sensor=i32(owner),
        in_offset=np.array(offset),
        in_scale=np.array(scale),
        actuator_names=tuple(act_names),
        act_id=i32(ids),
        act_centre=np.array(centre),
        act_half=np.array(half),
        root=int(rid),
        axis="xyz".index(forward[-1]),
        sign=-1.0 if forward.startswith("-") else 1.0,
    )
