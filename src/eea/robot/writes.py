"""The writes of a simulator's fields into MuJoCo's model, resolved once per field table.

`eea.robot.parameters` names what a simulator may change (a kind and an entity); this
module resolves a table of such fields against a model into *writes* (for each field
column, the kind code and the model index it writes: one field may write several entries,
every geom of a list, every dof of a joint, every actuator of ``"*"``), checked before
anything is stepped, and holds the one rule the engines follow to write them
(`write_model`; mirrored in rollout/_fastloop.c and `eea.rollout.numpy_engine`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from eea.robot import stretch
from eea.robot.contacts import EVERY_GEOM, geom_ids
from eea.robot.parameters import Field

# Codes of the writes the engines perform (mirrored in rollout/_fastloop.c).
W_BODY_MASS = 0
W_GEOM_FRICTION = 1
W_SERVO_GAIN = 2
W_GEAR = 3
W_FORCE_LIMIT = 4
W_DOF_DAMPING = 5
W_DOF_ARMATURE = 6
W_DOF_FRICTIONLOSS = 7
W_SERVO_KV = 8
W_GEOM_SOLREF = 9
W_LENGTH_BODY = stretch.LENGTH_BODY  # 10-14: a body_length field's writes (eea.robot.stretch)
W_LENGTH_GEOM = stretch.LENGTH_GEOM
W_LENGTH_SITE = stretch.LENGTH_SITE
W_LENGTH_CHILD = stretch.LENGTH_CHILD
W_LENGTH_TREE = stretch.LENGTH_TREE
LENGTH_CODES = (W_LENGTH_BODY, W_LENGTH_GEOM, W_LENGTH_SITE, W_LENGTH_CHILD, W_LENGTH_TREE)

DOF_CODES = {
    "joint_damping": W_DOF_DAMPING,
    "joint_armature": W_DOF_ARMATURE,
    "joint_frictionloss": W_DOF_FRICTIONLOSS,
}
"""The joint kinds: each writes every degree of freedom of its joint."""

ACTUATOR = mujoco.mjtObj.mjOBJ_ACTUATOR


@dataclass(frozen=True)
class Writes:
    """A resolved field table: what each engine writes for each field column.

    Attributes:
        column: (w,) int32 the field column whose value is written.
        code: (w,) int32 the write's kind (``W_*``).
        index: (w,) int32 the body, geom, site, actuator or dof index.
        aux: (w,) int32 what else a write needs: the size component a ``body_length``
            geom or site write scales (-1: none); for its body write, 1 where a
            ``body_mass`` write of the body comes first.
    """

    column: np.ndarray
    code: np.ndarray
    index: np.ndarray
    aux: np.ndarray


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str, what: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        count = {"body": model.nbody, "actuator": model.nu, "joint": model.njnt}.get(what, 0)
        names = [mujoco.mj_id2name(model, obj, k) for k in range(count)]
        shown = [n for n in names if n][:40]
        more = " ..." if len(shown) == 40 else ""
        plural = {"body": "bodies"}.get(what, what + "s")
        raise ValueError(
            f"{what} {name!r} is not in the robot's model (its {plural}: "
            f"{', '.join(shown) or 'none named'}{more})"
        )
    return int(i)


def is_servo(model: mujoco.MjModel, actuator: int) -> bool:
    """Whether an actuator is a position servo (affine bias with bias[1] = -gain[0])."""
    return bool(
        int(model.actuator_biastype[actuator]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
        and model.actuator_gainprm[actuator, 0] != 0.0
        and model.actuator_biasprm[actuator, 1] == -model.actuator_gainprm[actuator, 0]
    )


def resolve(model: mujoco.MjModel, fields: tuple[Field, ...]) -> Writes:
    """The writes of a field table, every name resolved against the model.

    ``body_length`` writes come last, in field order (they scale the mass and inertia a
    ``body_mass`` write of the same body left).

    Raises:
        ValueError: for a name the model does not have, or a kind that writes no field.
    """
    column, code, index, aux = [], [], [], []
    lengths: list[tuple[int, int, int, int]] = []

    def add(c: int, k: int, i: int, a: int = -1) -> None:
        column.append(c)
        code.append(k)
        index.append(i)
        aux.append(a)

    for c, f in enumerate(fields):
        if f.kind == "body_mass":
            b = _id(model, mujoco.mjtObj.mjOBJ_BODY, f.name, "body")
            if b == 0 or not model.body_mass[b] > 0.0:
                raise ValueError(f"body {f.name!r} has no mass to change (world or massless)")
            add(c, W_BODY_MASS, b)
        elif f.kind in ("geom_friction", "geom_solref"):
            for g in geom_ids(model, f.name):
                add(c, W_GEOM_FRICTION if f.kind == "geom_friction" else W_GEOM_SOLREF, g)
        elif f.kind in ("actuator_gain", "actuator_force_limit", "servo_kv"):
            every = f.name == EVERY_GEOM  # one value over every actuator (an addition's)
            ids = range(model.nu) if every else [_id(model, ACTUATOR, f.name, "actuator")]
            for a in ids:
                if f.kind == "actuator_force_limit":
                    add(c, W_FORCE_LIMIT, a)
                elif f.kind == "servo_kv":
                    if not is_servo(model, a):
                        name = model.actuator(a).name
                        raise ValueError(f"actuator {name!r} is not a position servo (no kv)")
                    add(c, W_SERVO_KV, a)
                else:
                    add(c, W_SERVO_GAIN if is_servo(model, a) else W_GEAR, a)
        elif f.kind in DOF_CODES:  # "*": every degree of freedom (an addition's)
            if f.name == EVERY_GEOM:
                dofs = range(model.nv)
            else:
                j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, f.name, "joint")
                dof = int(model.jnt_dofadr[j])
                dofs = range(dof, dof + _joint_dofs(model, j))
            for d in dofs:
                add(c, DOF_CODES[f.kind], d)
        elif f.kind == "body_length":
            b = _id(model, mujoco.mjtObj.mjOBJ_BODY, f.name, "body")
            lengths.extend((c, k, i, a) for k, i, a in stretch.length_writes(model, b))
        else:
            raise ValueError(f"parameter kind {f.kind!r} writes no model field")
    massed = {i for k, i in zip(code, index) if k == W_BODY_MASS}
    for c, k, i, a in lengths:
        add(c, k, i, int(i in massed) if k == W_LENGTH_BODY else a)
    as32 = lambda v: np.array(v, dtype=np.int32)  # noqa: E731
    return Writes(as32(column), as32(code), as32(index), as32(aux))


DOF_FIELDS = {
    W_DOF_DAMPING: "dof_damping",
    W_DOF_ARMATURE: "dof_armature",
    W_DOF_FRICTIONLOSS: "dof_frictionloss",
}
"""The MjModel field each per-dof write code writes (the engines and export read it)."""


def _joint_dofs(model: mujoco.MjModel, joint: int) -> int:
    kind = int(model.jnt_type[joint])
    return {int(mujoco.mjtJoint.mjJNT_FREE): 6, int(mujoco.mjtJoint.mjJNT_BALL): 3}.get(kind, 1)


def default_values(model: mujoco.MjModel, fields: tuple[Field, ...]) -> np.ndarray:
    """Each field's value in the unchanged model, shape (q,).

    Masses are absolute (kg), gains the factor 1, an unlimited force limit infinite.

    Raises:
        ValueError: for a name the model does not have, or a friction of every geom in a
            model whose geoms do not share one sliding friction (the unchanged robot would
            then have no single value).
    """
    writes = resolve(model, fields)
    out = np.empty(len(fields))
    for f in fields:
        if f.kind in ("geom_friction", "geom_solref"):
            table = model.geom_friction if f.kind == "geom_friction" else model.geom_solref
            values = np.unique(table[geom_ids(model, f.name), 0])
            what = "sliding friction" if f.kind == "geom_friction" else "time constant"
            if len(values) > 1:
                raise ValueError(
                    f"{f.kind} of geom {f.name!r} needs one {what} shared by "
                    f"the geoms it names (the model has {values.min():g} to {values.max():g}); "
                    "name geoms that share one, as a list or a pattern (the feet: "
                    '["FL", "FR", "RL", "RR"]), or declare one parameter per geom'
                )
    for c in range(len(fields)):
        k = int(np.flatnonzero(writes.column == c)[0])
        code, i = int(writes.code[k]), int(writes.index[k])
        if code == W_BODY_MASS:
            out[c] = model.body_mass[i]
        elif code == W_GEOM_FRICTION:
            out[c] = model.geom_friction[i, 0]
        elif code in (W_SERVO_GAIN, W_GEAR):
            out[c] = 1.0
        elif code == W_FORCE_LIMIT:
            limited = model.actuator_forcelimited[i] != 0
            out[c] = model.actuator_forcerange[i, 1] if limited else np.inf
        elif code == W_SERVO_KV:
            out[c] = -model.actuator_biasprm[i, 2]
        elif code == W_GEOM_SOLREF:
            out[c] = model.geom_solref[i, 0]
        elif code == W_LENGTH_BODY:
            out[c] = 1.0
        else:
            out[c] = getattr(model, DOF_FIELDS[code])[i]
    return out


def write_model(
    model: mujoco.MjModel, base: mujoco.MjModel, writes: Writes, values: np.ndarray
) -> None:
    """Write one simulator's field values into ``model`` (the engines' rule, in Python).

    Args:
        model: the model to change (a copy of ``base``).
        base: the unchanged model (default masses, inertias, gains, gears).
        writes: the resolved table.
        values: (q,) the field values.

    The caller runs ``mj_setConst`` afterwards.
    """
    for c, code, i, aux in zip(writes.column, writes.code, writes.index, writes.aux):
        v = float(values[c])
        if code in LENGTH_CODES:
            view = lambda name: getattr(model, name)[None]  # noqa: E731
            stretch.apply(view, base, int(code), int(i), int(aux), np.array([v]))
        elif code == W_BODY_MASS:
            model.body_mass[i] = v
            model.body_inertia[i] = base.body_inertia[i] * (v / base.body_mass[i])
        elif code == W_GEOM_FRICTION:
            model.geom_friction[i, 0] = v
        elif code == W_SERVO_GAIN:
            model.actuator_gainprm[i, 0] = base.actuator_gainprm[i, 0] * v
            model.actuator_biasprm[i, 1] = base.actuator_biasprm[i, 1] * v
        elif code == W_GEAR:
            model.actuator_gear[i, 0] = base.actuator_gear[i, 0] * v
        elif code == W_FORCE_LIMIT:
            model.actuator_forcelimited[i] = 1
            model.actuator_forcerange[i] = (-v, v)
        elif code == W_SERVO_KV:
            model.actuator_biasprm[i, 2] = -v
        elif code == W_GEOM_SOLREF:
            model.geom_solref[i, 0] = v
        else:
            getattr(model, DOF_FIELDS[int(code)])[i] = v


def changed_model(
    base: mujoco.MjModel, fields: tuple[Field, ...], values: np.ndarray
) -> mujoco.MjModel:
    """A copy of ``base`` with one simulator's field values written in (for single runs).

    Args:
        base: the unchanged model.
        fields: the field table.
        values: (q,) the field values.

    Returns:
        A new MjModel with the fields and the derived constants (``mj_setConst``) updated.
    """
    model = base.__copy__()
    write_model(model, base, resolve(base, fields), np.asarray(values, dtype=np.float64))
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return model
