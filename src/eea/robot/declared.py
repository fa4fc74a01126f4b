"""A robot's model as its maker ships it, with what eea needs declared in the configuration.

A MuJoCo Menagerie model is a scene that includes the robot, drives its joints with torque
motors, names no sensor, and may come without its visual meshes. eea makes its own copy
of such a model (MuJoCo's `mujoco.MjSpec` resolves the includes), never the file itself:

* visual meshes that are not there are left out, with the geoms that only show them
  (MuJoCo's ``discardvisual``); a mesh a colliding geom needs is refused in one line;
* the sensors the network reads can be declared instead of written into the XML
  (``[robot] touch``, ``joint_angles``, ``joint_velocities``, ``orientation``,
  ``angular_velocity``): eea adds the sites and sensors;
* torque motors can be replaced by position servos (``[robot] servo_kp``, ``servo_kv``,
  ``servo_range``): each motor becomes a position actuator on its joint whose command
  range is the joint's range or a keyframe's pose +- ``servo_span``, and whose force limit
  is the motor's torque range.

A file that needs none of this is compiled as written (`eea.robot.mjcf`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from eea.robot.spec import RobotSpec
from eea.robot.wiring import WiringError

TOUCH_MARGIN = 1.5
"""A declared touch sensor's site: a sphere this many times the foot geom's radius."""


@dataclass(frozen=True)
class Prepared:
    """A model file made ready for eea.

    Attributes:
        text: the MJCF of eea's copy (self-contained: includes merged, asset paths
            absolute, the declared sensors and servos in it).
        notes: one-line notes on what was changed (a warning each).
    """

    text: str
    notes: tuple[str, ...]


def needs_spec(path: Path, spec: RobotSpec) -> bool:
    """Whether the file must be rewritten (else it is compiled exactly as written)."""
    if spec.touch or spec.joint_angles or spec.joint_velocities:
        return True
    if spec.orientation or spec.angular_velocity or spec.servo_kp > 0:
        return True
    text = path.read_text(errors="replace")
    if "<include" in text:
        return True
    if "<mesh" not in text:
        return False
    try:
        model_spec = mujoco.MjSpec.from_file(str(path))
    except ValueError:
        return False  # the plain route says what is wrong with it
    return any(m.file and _mesh_path(model_spec, m.file) is None for m in model_spec.meshes)


def _mesh_path(spec: mujoco.MjSpec, file: str) -> Path | None:
    """Where a mesh file is: under the model's mesh folder, or as named; None: nowhere."""
    base = Path(spec.modelfiledir)
    named = Path(file)
    relative = (
        named.relative_to(base) if named.is_absolute() and named.is_relative_to(base) else named
    )
    for candidate in (base / spec.meshdir / relative, base / relative, named):
        if candidate.is_file():
            return candidate.resolve()
    return None


def _drop_missing_meshes(model_spec: mujoco.MjSpec, where: str) -> list[str]:
    missing = {}
    for mesh in model_spec.meshes:
        if not mesh.file:
            continue
        found = _mesh_path(model_spec, mesh.file)
        if found is None:
            missing[mesh.name] = mesh.file
        else:
            mesh.file = str(found)
    model_spec.meshdir = ""
    if not missing:
        return []
    for geom in model_spec.geoms:
        if geom.meshname in missing and (geom.contype or geom.conaffinity):
            raise WiringError(
                f"config [robot] mjcf: {where}: mesh {Path(missing[geom.meshname]).name!r} is "
                f"not there, and geom {geom.name or geom.meshname!r} collides with it"
            )
    model_spec.compiler.discardvisual = True
    return [
        f"{len(missing)} visual meshes of {where} are not there: left out with the geoms "
        "that only show them (the video shows the collision geoms)"
    ]


def _named(model_spec: mujoco.MjSpec, kind: str, name: str, field: str):
    found = getattr(model_spec, kind)(name)
    if found is None:
        plural = {"body": "bodies"}.get(kind, kind + "s")
        every = [e.name for e in getattr(model_spec, plural) if e.name]
        raise WiringError(
            f"config [robot] {field}: no {kind} named {name!r} in the model; it has "
            f"{', '.join(every[:30])}{' ...' if len(every) > 30 else ''}"
        )
    return found


def _add_touch(model_spec: mujoco.MjSpec, name: str) -> None:
    """A touch sensor ``NAME_touch`` over a geom (a sphere around it) or a body (its geoms)."""
    geom = model_spec.geom(name)
    if geom is not None:
        body, pos = geom.parent, np.array(geom.pos)
        radius = float(np.max(geom.size[:3])) if geom.size is not None else 0.02
    else:
        body = _named(model_spec, "body", name, "touch")
        pos, radius = np.zeros(3), 0.0
        for g in body.geoms:
            radius = max(radius, float(np.linalg.norm(g.pos)) + float(np.max(g.size[:3])))
    site = body.add_site(
        name=f"eea_{name}_touch", pos=pos, size=[max(radius, 1e-3) * TOUCH_MARGIN, 0, 0]
    )
    site.type = mujoco.mjtGeom.mjGEOM_SPHERE
    model_spec.add_sensor(
        name=f"{name}_touch",
        type=mujoco.mjtSensor.mjSENS_TOUCH,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=site.name,
    )


def _frame_of(model_spec: mujoco.MjSpec, name: str, field: str) -> tuple[mujoco.mjtObj, str]:
    """A site or a body of that name, as a sensor's object."""
    if model_spec.site(name) is not None:
        return mujoco.mjtObj.mjOBJ_SITE, name
    _named(model_spec, "body", name, field)
    return mujoco.mjtObj.mjOBJ_BODY, name


def _add_sensors(model_spec: mujoco.MjSpec, spec: RobotSpec) -> None:
    for name in spec.touch:
        _add_touch(model_spec, name)
    for field, names, kind, suffix in (
        ("joint_angles", spec.joint_angles, mujoco.mjtSensor.mjSENS_JOINTPOS, "angle"),
        ("joint_velocities", spec.joint_velocities, mujoco.mjtSensor.mjSENS_JOINTVEL, "velocity"),
    ):
        for joint in names:
            _named(model_spec, "joint", joint, field)
            model_spec.add_sensor(
                name=f"{joint}_{suffix}",
                type=kind,
                objtype=mujoco.mjtObj.mjOBJ_JOINT,
                objname=joint,
            )
    if spec.orientation:
        objtype, objname = _frame_of(model_spec, spec.orientation, "orientation")
        model_spec.add_sensor(
            name="up", type=mujoco.mjtSensor.mjSENS_FRAMEZAXIS, objtype=objtype, objname=objname
        )
    if spec.angular_velocity:
        site = model_spec.site(spec.angular_velocity)
        if site is None:
            body = _named(model_spec, "body", spec.angular_velocity, "angular_velocity")
            site = body.add_site(name=f"eea_{spec.angular_velocity}_gyro")
        model_spec.add_sensor(
            name="gyro",
            type=mujoco.mjtSensor.mjSENS_GYRO,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=site.name,
        )


def _servo_ranges(
    model: mujoco.MjModel, joints: list[int], spec: RobotSpec
) -> list[tuple[float, float]]:
    """Each servo's command range: its joint's range, or a keyframe's pose +- the span."""
    ranges = [(float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])) for j in joints]
    if spec.servo_range == "joint":
        return ranges
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, spec.servo_range)
    if key < 0:
        keys = [model.key(k).name for k in range(model.nkey)]
        raise WiringError(
            f"config [robot] servo_range must be joint or a keyframe of the model "
            f"({', '.join(keys) or 'it has none'}), got {spec.servo_range!r}"
        )
    out = []
    for (lo, hi), j in zip(ranges, joints):
        q = float(model.key_qpos[key, model.jnt_qposadr[j]])
        out.append((max(lo, q - spec.servo_span), min(hi, q + spec.servo_span)))
    return out


def _add_servos(model_spec: mujoco.MjSpec, spec: RobotSpec, where: str) -> None:
    """Every torque motor on a hinge or slide joint becomes a position servo."""
    model = compile_checked(model_spec, where)
    motors = [
        a
        for a in range(model.nu)
        if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
        and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)
    ]
    if not motors:
        raise WiringError(
            "config [robot] servo_kp: the model has no torque motor on a joint to make a servo of"
        )
    joints = [int(model.actuator_trnid[a, 0]) for a in motors]
    for j in joints:
        if not model.jnt_limited[j]:
            raise WiringError(
                f"config [robot] servo_kp: joint {model.joint(j).name!r} has no range for a "
                "servo's command range"
            )
    ranges = _servo_ranges(model, joints, spec)
    for a, j, (lo, hi) in zip(motors, joints, ranges):
        actuator = model_spec.actuator(model.actuator(a).name)
        torque = model.actuator_ctrlrange[a] * model.actuator_gear[a, 0]
        actuator.set_to_position(kp=spec.servo_kp, kv=spec.servo_kv)
        actuator.gear[0] = 1.0
        actuator.ctrlrange = [lo, hi]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if model.actuator_ctrllimited[a] and np.all(np.isfinite(torque)):
            actuator.forcerange = [float(min(torque)), float(max(torque))]
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if not math.isfinite(lo) or not hi > lo:
            raise WiringError(
                f"config [robot] servo_span: joint {model.joint(j).name!r} gets an empty command "
                "range; widen servo_span"
            )


def prepare(path: Path, spec: RobotSpec) -> Prepared:
    """The text of eea's copy of a model file, and what was changed in it.

    Its includes merged, missing visual meshes left out, the declared sensors and servos
    added.

    Raises:
        WiringError: one line, for a file MuJoCo cannot parse or compile, a missing mesh
            that collides, or a declaration that names nothing in the model.
    """
    where = repr(str(path))
    try:
        model_spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as err:
        first = (str(err).strip().splitlines() or ["invalid model"])[0]
        raise WiringError(f"config [robot] mjcf: cannot read {where}: {first}") from None
    notes = _drop_missing_meshes(model_spec, where)
    model_spec.texturedir = str((Path(model_spec.modelfiledir) / model_spec.texturedir).resolve())
    _add_sensors(model_spec, spec)
    if spec.servo_kp > 0:
        _add_servos(model_spec, spec, where)
    compile_checked(model_spec, where)
    return Prepared(model_spec.to_xml(), tuple(notes))


def compile_checked(model_spec: mujoco.MjSpec, where: str) -> mujoco.MjModel:
    """Compile eea's copy, saying in one line why it does not compile.

    Raises:
        WiringError: naming the file; a missing mesh the physics still needs (a body with
            no ``<inertial>`` takes its mass from its geoms, visual ones included) says so.
    """
    try:
        return model_spec.compile()
    except ValueError as err:
        first = (str(err).strip().splitlines() or ["invalid model"])[0]
        if "Error opening file" in first and model_spec.compiler.discardvisual:
            raise WiringError(
                f"config [robot] mjcf: {where}: a visual mesh is not there and the physics "
                "needs it (a body with no explicit <inertial> takes its mass from its geoms, "
                f"visual ones included; {first.removeprefix('Error: ')}): restore the meshes"
            ) from None
        raise WiringError(f"config [robot] mjcf: cannot compile {where}: {first}") from None
