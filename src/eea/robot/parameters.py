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
``joint_armature``          joint     armature (rotor inertia) of each of the joint's
                                      degrees of freedom, absolute
``joint_frictionloss``      joint     dry friction of each of the joint's degrees of freedom,
                                      absolute
``servo_kv``                actuator  a position servo's damping kv (its velocity bias),
                                      absolute
``geom_solref``             geom      the contacts' time constant (solref's first number),
                                      absolute, shared by every geom named (as friction)
``body_length``             body      a factor in [0.05, 1] on the body's segment (joint to
                                      centre of mass): a lost or shortened leg, its geoms,
                                      sites, children, mass and inertia shrunk with it
                                      (`eea.robot.stretch`)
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

from eea.errors import ConfigError
from eea.robot.contacts import EVERY_GEOM, GEOM_LIST
from eea.robot.stretch import LENGTH_MIN

MAX_MASS = 10_000.0
"""The largest body mass (kg) a configuration or a target file may give."""

KINDS: tuple[str, ...] = (
    "body_mass",
    "sensor_lag",
    "geom_friction",
    "actuator_gain",
    "actuator_force_limit",
    "joint_damping",
    "joint_armature",
    "joint_frictionloss",
    "servo_kv",
    "geom_solref",
    "body_length",
)
"""Every parameter kind, in the order of the documentation."""

ENTITY: dict[str, str] = {
    "body_mass": "body",
    "sensor_lag": "sensor",
    "geom_friction": "geom",
    "actuator_gain": "actuator",
    "actuator_force_limit": "actuator",
    "joint_damping": "joint",
    "joint_armature": "joint",
    "joint_frictionloss": "joint",
    "servo_kv": "actuator",
    "geom_solref": "geom",
    "body_length": "body",
}
"""The key that names what each kind changes."""

PREFIX: dict[str, str] = {
    "body_mass": "mass_increase",
    "sensor_lag": "lag",
    "geom_friction": "friction",
    "actuator_gain": "gain",
    "actuator_force_limit": "force_limit",
    "joint_damping": "damping",
    "joint_armature": "armature",
    "joint_frictionloss": "frictionloss",
    "servo_kv": "kv",
    "geom_solref": "solref",
    "body_length": "length",
}
"""Column prefix of each kind in passes.csv (``PREFIX_LABEL``)."""

SHARED = ("geom_friction", "geom_solref")
"""Kinds whose one value may be shared by several geoms (a list or a pattern)."""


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
    shared = kind in SHARED  # one value over several geoms: a list or a pattern
    if shared and isinstance(name, list):
        if not name or not all(isinstance(n, str) and n and GEOM_LIST not in n for n in name):
            raise ConfigError(f"{at} {key} must be a name or a list of names, got {name!r}")
        name = GEOM_LIST.join(name)
    if not isinstance(name, str) or not name:
        raise ConfigError(f'{at} needs {key} = "NAME" (what the {kind} changes)')
    if not shared and any(c in name for c in "*?[|"):
        raise ConfigError(
            f"{at} {key} = {name!r}: patterns are only allowed for {' and '.join(SHARED)}"
        )
    return kind, name


PARAMETER_BOUNDS: dict[str, tuple[float, float]] = {
    "body_mass": (0.0, MAX_MASS),
    "sensor_lag": (0, 100_000),
    "geom_friction": (0.0, 100.0),
    "actuator_gain": (0.0, 1000.0),
    "actuator_force_limit": (0.0, 1e7),
    "joint_damping": (0.0, 1e7),
    "joint_armature": (0.0, 1e4),
    "joint_frictionloss": (0.0, 1e7),
    "servo_kv": (0.0, 1e7),
    "geom_solref": (1e-4, 10.0),
    "body_length": (LENGTH_MIN, 1.0),
}
"""Where each kind's range must lie (kg added, steps, coefficient, factor, N or N m, N s/m);
an event's and a target's value too, but for masses (kg added: negative too) and lags."""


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
        lo_ok, hi_ok = PARAMETER_BOUNDS[kind]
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
