"""What a simulator may change in the robot's model: named, bounded parameters (docs/spec.md §3).

A *parameter* is one unknown of the estimation (or one hidden value of a target), a
named model quantity of a given kind:

==========================  ========  ======================================================
kind                        names a   value
==========================  ========  ======================================================
``body_mass``               body      kg added to the body's default mass (inertia scaled
                                      by the same factor: the shape is kept)
``sensor_lag``              sensor    control steps the sensor's values are delayed (integer)
``geom_friction``           geom      sliding friction coefficient, absolute, shared by every
                                      geom named: a name, a list of names (``["FL", "FR"]``)
                                      or a pattern (``"*_foot"``; ``"*"``: every geom, the
                                      floor included). MuJoCo takes the larger of two
                                      touching geoms' coefficients, or the one of higher
                                      contact priority (`friction_notes` warns)
``actuator_gain``           actuator  a factor on the actuator's gain: kp of a position servo
                                      (its gain and its position bias together), the gear of
                                      any other actuator
``actuator_force_limit``    actuator  the largest force or torque, absolute (turns the limit
                                      on)
``joint_damping``           joint     damping of each of the joint's degrees of freedom,
                                      absolute
==========================  ========  ======================================================

Lags are applied by the engines to the sensor series; every other kind writes model
fields. A simulator therefore is a table of *fields* (the model-writing parameters, as
(kind, name) pairs), one value row per simulation, and one lag per wired sensor; the
model value of a ``body_mass`` field is the absolute mass (default + increase), of an
``actuator_gain`` field the factor, of the others the absolute value.

Engines receive a resolved table of *writes*: for each field column, the kind code and
the model index it writes (one field may write several entries: every geom, every dof
of a joint), checked against the model before anything is stepped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from eea.errors import ConfigError
from eea.robot.contacts import EVERY_GEOM, GEOM_LIST, geom_ids

MAX_MASS = 10_000.0
"""The largest body mass (kg) a configuration or a target file may give."""

KINDS: tuple[str, ...] = (
    "body_mass",
    "sensor_lag",
    "geom_friction",
    "actuator_gain",
    "actuator_force_limit",
    "joint_damping",
)
"""Every parameter kind, in the order of the documentation."""

ENTITY: dict[str, str] = {
    "body_mass": "body",
    "sensor_lag": "sensor",
    "geom_friction": "geom",
    "actuator_gain": "actuator",
    "actuator_force_limit": "actuator",
    "joint_damping": "joint",
}
"""The key that names what each kind changes."""

PREFIX: dict[str, str] = {
    "body_mass": "mass_increase",
    "sensor_lag": "lag",
    "geom_friction": "friction",
    "actuator_gain": "gain",
    "actuator_force_limit": "force_limit",
    "joint_damping": "damping",
}
"""Column prefix of each kind in passes.csv (``PREFIX_LABEL``)."""

# Codes of the writes the engines perform (mirrored in rollout/_fastloop.c).
W_BODY_MASS = 0
W_GEOM_FRICTION = 1
W_SERVO_GAIN = 2
W_GEAR = 3
W_FORCE_LIMIT = 4
W_DOF_DAMPING = 5

ACTUATOR = mujoco.mjtObj.mjOBJ_ACTUATOR


@dataclass(frozen=True)
class Field:
    """One model-writing parameter of a simulator.

    Attributes:
        kind: one of `KINDS` other than ``sensor_lag``.
        name: the body, geom, actuator or joint it changes (``"*"``: every geom).
    """

    kind: str
    name: str


@dataclass(frozen=True)
class Parameter:
    """One estimated unknown: a kind, what it names, its range and its column label.

    Attributes:
        kind: one of `KINDS`.
        name: the body, sensor, geom, actuator or joint it changes.
        low: the smallest value a gene encodes (the kind's unit).
        high: the largest value a gene encodes.
        label: the column label (``PREFIX_label`` in passes.csv); the built-in
            quadruped's default unknowns use Table 1's numbers.
    """

    kind: str
    name: str
    low: float
    high: float
    label: str

    @property
    def column(self) -> str:
        """The parameter's column in passes.csv, e.g. ``mass_increase_1``."""
        return f"{PREFIX[self.kind]}_{self.label}"

    @property
    def integer(self) -> bool:
        """Whether the parameter takes whole values (lags)."""
        return self.kind == "sensor_lag"

    @property
    def field(self) -> Field:
        """The model field the parameter writes (not for lags)."""
        return Field(self.kind, self.name)


@dataclass(frozen=True)
class Writes:
    """A resolved field table: what each engine writes for each field column.

    Attributes:
        column: (w,) int32 the field column whose value is written.
        code: (w,) int32 the write's kind (``W_*``).
        index: (w,) int32 the body, geom, actuator or dof index.
    """

    column: np.ndarray
    code: np.ndarray
    index: np.ndarray


def parse_head(at: str, table: dict, value_key: str) -> tuple[str, str]:
    """The kind and the name of one ``[[...parameters]]`` table, checked.

    Args:
        at: where the table is, for messages (``config [[estimation.parameters]] 2``).
        table: the parsed table.
        value_key: its one other key (``range`` or ``value``).

    Raises:
        ConfigError: one line, for an unknown kind or key, or a missing name.
    """
    kind = table.get("kind")
    if kind not in KINDS:
        raise ConfigError(f"{at} kind must be one of {', '.join(KINDS)}, got {kind!r}")
    key = ENTITY[kind]
    allowed = {"kind", key, value_key}
    for k in table:
        if k not in allowed:
            raise ConfigError(
                f"{at} has an unknown key {k!r}; allowed: {', '.join(sorted(allowed))}"
            )
    name = table.get(key)
    if kind == "geom_friction" and isinstance(name, list):  # one value over several geoms
        if not name or not all(isinstance(n, str) and n and GEOM_LIST not in n for n in name):
            raise ConfigError(f"{at} {key} must be a name or a list of names, got {name!r}")
        name = GEOM_LIST.join(name)
    if not isinstance(name, str) or not name:
        raise ConfigError(f'{at} needs {key} = "NAME" (what the {kind} changes)')
    if kind != "geom_friction" and any(c in name for c in "*?[|"):
        raise ConfigError(f"{at} {key} = {name!r}: patterns are only allowed for geom_friction")
    return kind, name


_PARAMETER_BOUNDS: dict[str, tuple[float, float]] = {
    "body_mass": (0.0, MAX_MASS),
    "sensor_lag": (0, 100_000),
    "geom_friction": (0.0, 100.0),
    "actuator_gain": (0.0, 1000.0),
    "actuator_force_limit": (0.0, 1e7),
    "joint_damping": (0.0, 1e7),
}
"""Where each kind's range must lie (kg added, steps, coefficient, factor, N or N m, N s/m)."""


def parse_parameters(
    where: str, raw: Any, table_name: str = "estimation.parameters"
) -> tuple[Parameter, ...]:
    """``[[estimation.parameters]]``: one bounded unknown per table (`eea.robot.parameters`).

    ``table_name`` names the array of tables in messages (``estimation.trial_parameters``).
    """
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ConfigError(f"{where} must be a list of tables ([[{table_name}]])")
    out: list[Parameter] = []
    for i, table in enumerate(raw):
        at = f"config [[{table_name}]] {i + 1}"
        kind, name = parse_head(at, table, "range")
        lo_ok, hi_ok = _PARAMETER_BOUNDS[kind]
        allowed_range = f"[{lo_ok:g}, {hi_ok:g}]"
        rng = table.get("range")
        integer = kind == "sensor_lag"
        if (
            not isinstance(rng, list)
            or len(rng) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in rng)
            or (integer and not all(isinstance(v, int) for v in rng))
            or not all(math.isfinite(v) for v in rng)
        ):
            what = "whole numbers" if integer else "numbers"
            raise ConfigError(f"{at} range must be [low, high], two {what} in {allowed_range}")
        low, high = float(rng[0]), float(rng[1])
        if low > high:
            raise ConfigError(f"{at} range must have low <= high, got [{rng[0]}, {rng[1]}]")
        if low < lo_ok or high > hi_ok:
            raise ConfigError(f"{at} range must lie in {allowed_range}, got [{rng[0]}, {rng[1]}]")
        label = "all" if name == EVERY_GEOM else name.replace(GEOM_LIST, "+")
        p = Parameter(kind, name, low, high, label)
        if any(q.column == p.column for q in out):
            raise ConfigError(f"{at} declares {kind} of {name!r} a second time")
        out.append(p)
    return tuple(out)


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

    Raises:
        ValueError: for a name the model does not have, or a kind that writes no field.
    """
    column, code, index = [], [], []

    def add(c: int, k: int, i: int) -> None:
        column.append(c)
        code.append(k)
        index.append(i)

    for c, f in enumerate(fields):
        if f.kind == "body_mass":
            b = _id(model, mujoco.mjtObj.mjOBJ_BODY, f.name, "body")
            if b == 0 or not model.body_mass[b] > 0.0:
                raise ValueError(f"body {f.name!r} has no mass to change (world or massless)")
            add(c, W_BODY_MASS, b)
        elif f.kind == "geom_friction":
            for g in geom_ids(model, f.name):
                add(c, W_GEOM_FRICTION, g)
        elif f.kind in ("actuator_gain", "actuator_force_limit"):
            every = f.name == EVERY_GEOM  # one value over every actuator (an addition's)
            ids = range(model.nu) if every else [_id(model, ACTUATOR, f.name, "actuator")]
            for a in ids:
                if f.kind == "actuator_force_limit":
                    add(c, W_FORCE_LIMIT, a)
                else:
                    add(c, W_SERVO_GAIN if is_servo(model, a) else W_GEAR, a)
        elif f.kind == "joint_damping":
            j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, f.name, "joint")
            dof, ndof = int(model.jnt_dofadr[j]), _joint_dofs(model, j)
            for d in range(dof, dof + ndof):
                add(c, W_DOF_DAMPING, d)
        else:
            raise ValueError(f"parameter kind {f.kind!r} writes no model field")
    as32 = lambda v: np.array(v, dtype=np.int32)  # noqa: E731
    return Writes(as32(column), as32(code), as32(index))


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
        if f.kind == "geom_friction":
            values = np.unique(model.geom_friction[geom_ids(model, f.name), 0])
            if len(values) > 1:
                raise ValueError(
                    f"geom_friction of geom {f.name!r} needs one sliding friction shared by "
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
        else:
            out[c] = model.dof_damping[i]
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
    for c, code, i in zip(writes.column, writes.code, writes.index):
        v = float(values[c])
        if code == W_BODY_MASS:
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
        else:
            model.dof_damping[i] = v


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
