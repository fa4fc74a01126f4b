"""Differences nobody declared: a target whose physics differs where no unknown can say.

Every real robot differs from its model in ways nobody declared: its joints' armature and
friction, its contacts' softness, its servos' gains. A simulated target can be made such a
robot with ``[[target.model]]`` tables, each naming a model quantity no
``[[estimation.parameters]]`` kind estimates, the entities it changes (a name, a list or
a ``fnmatch`` pattern, ``"*"`` for all) and its new value::

    [[target.model]]
    kind = "joint_armature"     # see CHANGES
    joint = "*"
    value = 0.02

The target is then its own robot: eea's copy of the model (`eea.robot.model.Robot.mjcf`)
with the changes written in by MuJoCo's `mujoco.MjSpec`, the same sensors, actuators and
start state. Its declared differences (``[[target.parameters]]``, masses, lags) apply on
top, and the oracle explores in it (`eea.study.baselines.oracle`).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import fnmatch
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from eea.errors import ConfigError
from eea.robot.model import Robot

CHANGES: dict[str, tuple[str, str, int]] = {
    # kind: (entity key, what it writes, numbers in its value)
    "joint_armature": ("joint", "armature of every degree of freedom of the joint", 1),
    "joint_frictionloss": ("joint", "dry friction (frictionloss) of the joint", 1),
    "joint_stiffness": ("joint", "spring stiffness of the joint", 1),
    "geom_solref": ("geom", "contact softness: solref (time constant, damping ratio)", 2),
    "geom_solimp": ("geom", "contact impedance: solimp (5 numbers)", 5),
    "servo_kp": ("actuator", "a position servo's stiffness kp (its gain and position bias)", 1),
    "servo_kv": ("actuator", "a position servo's damping kv (its velocity bias)", 1),
    "actuator_gear": ("actuator", "an actuator's gear (its force per unit of command)", 1),
}
"""The model quantities a ``[[target.model]]`` table may change."""


@dataclasses.dataclass(frozen=True)
class Change:
    """One undeclared difference.

    Attributes:
        kind: one of `CHANGES`.
        name: the entity (a name, names joined by ``|``, or a pattern).
        value: its new value (one number, or as many as the kind takes).
    """

    kind: str
    name: str
    value: tuple[float, ...]

    def table(self) -> str:
        """The change as a target file's ``[[target.model]]`` table."""
        entity = CHANGES[self.kind][0]
        names = self.name.split("|")
        shown = (
            f'"{names[0]}"' if len(names) == 1 else "[" + ", ".join(f'"{n}"' for n in names) + "]"
        )
        value = repr(self.value[0]) if len(self.value) == 1 else repr(list(self.value))
        return f'[[target.model]]\nkind = "{self.kind}"\n{entity} = {shown}\nvalue = {value}\n\n'


def parse_changes(where: str, raw: Any) -> tuple[Change, ...]:
    """``[[target.model]]``: one change per table, checked (names against the model later).

    Raises:
        ConfigError: one line naming the table and what is allowed.
    """
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ConfigError(f"{where} [[target.model]] must be a list of tables")
    out = []
    for i, table in enumerate(raw):
        at = f"{where} [[target.model]] {i + 1}"
        kind = table.get("kind")
        if kind not in CHANGES:
            raise ConfigError(f"{at} kind must be one of {', '.join(CHANGES)}, got {kind!r}")
        entity, _, count = CHANGES[kind]
        for key in table:
            if key not in ("kind", entity, "value"):
                raise ConfigError(
                    f"{at} has an unknown key {key!r}; allowed: kind, {entity}, value"
                )
        name = table.get(entity)
        if isinstance(name, list) and name and all(isinstance(n, str) and n for n in name):
            name = "|".join(name)
        if not isinstance(name, str) or not name:
            raise ConfigError(f'{at} needs {entity} = "NAME" (a name, a list or a pattern)')
        value = table.get("value")
        values = value if isinstance(value, list) else [value]
        ok = len(values) == count and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in values
        )
        if not ok:
            what = "a number" if count == 1 else f"a list of {count} numbers"
            raise ConfigError(f"{at} value must be {what} ({CHANGES[kind][1]}), got {value!r}")
        if kind in ("joint_armature", "joint_frictionloss", "joint_stiffness", "servo_kv") and (
            values[0] < 0
        ):
            raise ConfigError(f"{at} value must be >= 0, got {values[0]!r}")
        if kind in ("servo_kp", "actuator_gear") and not values[0] > 0:
            raise ConfigError(f"{at} value must be > 0, got {values[0]!r}")
        out.append(Change(kind, name, tuple(float(v) for v in values)))
    return tuple(out)


def _matching(elements: list, name: str, what: str, at: str) -> list:
    names = [e.name for e in elements]
    chosen = []
    for part in name.split("|"):
        hits = [e for e in elements if e.name and fnmatch.fnmatchcase(e.name, part)]
        if not hits:
            shown = ", ".join(n for n in names if n) or "none named"
            raise ConfigError(
                f"{at}: no {what} {part!r} in the robot's model (its {what}s: {shown})"
            )
        chosen.extend(h for h in hits if h not in chosen)
    return chosen


def _apply(model_spec: mujoco.MjSpec, change: Change, at: str) -> None:
    v = change.value
    if change.kind.startswith("joint_"):
        for joint in _matching(list(model_spec.joints), change.name, "joint", at):
            setattr(joint, change.kind.removeprefix("joint_"), v[0])
    elif change.kind.startswith("geom_"):
        for geom in _matching(list(model_spec.geoms), change.name, "geom", at):
            setattr(geom, change.kind.removeprefix("geom_"), list(v))
    else:
        for actuator in _matching(list(model_spec.actuators), change.name, "actuator", at):
            if change.kind == "actuator_gear":
                actuator.gear[0] = v[0]
                continue
            servo = actuator.biastype == mujoco.mjtBias.mjBIAS_AFFINE and actuator.gainprm[0] > 0
            if not servo:
                raise ConfigError(f"{at}: actuator {actuator.name!r} is not a position servo")
            if change.kind == "servo_kp":
                actuator.gainprm[0], actuator.biasprm[1] = v[0], -v[0]
            else:
                actuator.biasprm[2] = -v[0]


@contextlib.contextmanager
def exact_xml() -> Iterator[None]:
    """Within it, MuJoCo writes every number of an XML to 17 digits (it reads back exact).

    MuJoCo's XML writer prints 6 significant digits: an addition refined to 135.0618
    would be simulated as 135.062, and an estimate fitted with the exact value would not
    fit the model written. MuJoCo's own tests widen it with ``_mjPRIVATE__set_xml_precision``
    (the library pinned in pyproject.toml has it); where a build lacks it, 6 digits stay.
    """
    setter = getter = None
    try:
        lib = ctypes.CDLL(_library())
        setter, getter = lib._mjPRIVATE__set_xml_precision, lib._mjPRIVATE__get_xml_precision
    except (OSError, AttributeError, StopIteration):
        pass
    if setter is None or getter is None:
        yield
        return
    before = int(getter())
    setter(ctypes.c_int(17))
    try:
        yield
    finally:
        setter(ctypes.c_int(before))


def _library() -> str:
    folder = Path(mujoco.__file__).parent
    return str(next(p for p in sorted(folder.iterdir()) if p.name.startswith("libmujoco.so")))


def reality(robot: Robot, changes: tuple[Change, ...], where: str, exact: bool = False) -> Robot:
    """The robot with its undeclared differences written into a copy of its model.

    ``exact``: every number written to 17 digits (`exact_xml`: the additions' models); a
    target's model keeps MuJoCo's 6 (the published targets were made so).

    Raises:
        ConfigError: one line, for a name the model lacks or a change it cannot take.
    """
    if not changes:
        return robot
    model_spec = mujoco.MjSpec.from_string(robot.mjcf)
    for i, change in enumerate(changes):
        _apply(model_spec, change, f"{where} [[target.model]] {i + 1}")
    try:
        model_spec.compile()
    except ValueError as err:
        first = (str(err).strip().splitlines() or ["invalid model"])[0]
        raise ConfigError(
            f"{where} [[target.model]]: the changed model does not compile: {first}"
        ) from None
    with exact_xml() if exact else contextlib.nullcontext():
        text = model_spec.to_xml()
    changed = dataclasses.replace(robot, mjcf=text, notes=())
    if changed.wiring.sensor_names != robot.wiring.sensor_names or not np.array_equal(
        changed.wiring.act_id, robot.wiring.act_id
    ):
        raise ConfigError(f"{where} [[target.model]]: the changed model is wired otherwise")
    return changed


def entities(model: mujoco.MjModel, kind: str) -> list[str]:
    """The names a change of ``kind`` can name on this model, one by one.

    Servos: the position actuators; gears: every actuator; joints: every joint but a free
    one; geoms: ``"*"`` alone (contacts are changed together).
    """
    if kind == "actuator_gear":
        return [model.actuator(i).name for i in range(model.nu)]
    if kind.startswith("servo_"):
        servo = (model.actuator_biasprm[:, 1] == -model.actuator_gainprm[:, 0]) & (
            model.actuator_gainprm[:, 0] > 0
        )
        return [model.actuator(i).name for i in np.flatnonzero(servo)]
    if kind.startswith("joint_"):
        free = mujoco.mjtJoint.mjJNT_FREE
        return [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] != free]
    return ["*"]


def model_value(model: mujoco.MjModel, kind: str, names: list[str]) -> float:
    """The model's own median value of ``kind`` over the named entities (``"*"``: all).

    A servo's kp or kv, an actuator's gear, a joint's armature or dry friction (over its
    degrees of freedom), the contacts' time constant.
    """
    if kind.startswith("joint_"):
        joints = range(model.njnt) if names == ["*"] else [model.joint(n).id for n in names]
        free = mujoco.mjtJoint.mjJNT_FREE
        dofs = [model.jnt_dofadr[j] for j in joints if model.jnt_type[j] != free]
        field = model.dof_armature if kind == "joint_armature" else model.dof_frictionloss
        return float(np.median(field[dofs])) if dofs else 0.0
    if kind == "geom_solref":
        return float(np.median(model.geom_solref[:, 0]))
    ids = range(model.nu) if names == ["*"] else [model.actuator(n).id for n in names]
    ids = list(ids)
    column = {
        "servo_kp": model.actuator_gainprm[ids, 0],
        "servo_kv": -model.actuator_biasprm[ids, 2],
        "actuator_gear": model.actuator_gear[ids, 0],
    }[kind]
    return float(np.median(column))
