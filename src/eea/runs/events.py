"""Targets that change mid-run: damage, wear, another floor (``[[target.events]]``).

The seed names damage recovery as an application of the algorithm: a robot breaks in the
middle of a run, unannounced. A simulated target can schedule such changes::

    [[target.events]]
    after_trial = 4          # trials 5, 6, ... see it
    kind = "actuator_gain"   # any [[target.parameters]] kind, or sensor_stuck
    actuator = "knee_left"
    value = 0.0              # the left knee's servo dead

Each event sets one value in the words of the unknowns (`eea.robot.parameters`: a mass
in kg added to the default, a gain factor, a lower leg's length factor (``body_length``:
a leg lost or shortened), a friction, ...), or ``sensor_stuck``: the
sensor's delivered value held at ``value`` (a touch sensor at 0 or 1, any other in
[-1, 1]). Events depend only on the trial's number, so a resumed run, and a target program
answering a request for trial k, see each event at the same trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from eea.cycle.fault import STUCK
from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import ENTITY, MAX_MASS, PARAMETER_BOUNDS, parse_head
from eea.robot.wiring import IN_TOUCH


@dataclass(frozen=True)
class Event:
    """One scheduled change of a target.

    Attributes:
        after: the trial after which it happens (trials ``after + 1``, ... see it).
        kind: a parameter kind, or `STUCK`.
        name: what it changes (a body, geom, actuator, joint or sensor).
        value: its value from then on.
    """

    after: int
    kind: str
    name: str
    value: float

    def table(self) -> str:
        """The event as a target file's ``[[target.events]]`` table."""
        entity = "sensor" if self.kind == STUCK else ENTITY[self.kind]
        value = int(self.value) if self.kind == "sensor_lag" else self.value
        return (
            f'[[target.events]]\nafter_trial = {self.after}\nkind = "{self.kind}"\n'
            f'{entity} = "{self.name}"\nvalue = {value!r}\n\n'
        )


_BOUNDS: dict[str, tuple[float, float]] = {
    **{k: v for k, v in PARAMETER_BOUNDS.items() if k != "sensor_lag"},  # lags: [0, max_lag]
    "body_mass": (-MAX_MASS, MAX_MASS),
    STUCK: (-1.0, 1.0),
}


def parse_events(where: str, raw: Any, max_lag: int) -> tuple[Event, ...]:
    """``[[target.events]]``: one change per table, in trial order.

    Raises:
        ConfigError: one line naming the table and what is allowed.
    """
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ConfigError(f"{where} [[target.events]] must be a list of tables")
    out = []
    for i, table in enumerate(raw):
        at = f"{where} [[target.events]] {i + 1}"
        after = table.get("after_trial")
        if isinstance(after, bool) or not isinstance(after, int) or after < 1:
            raise ConfigError(
                f"{at} after_trial must be a whole number >= 1 (the trial after which it "
                f"happens), got {after!r}"
            )
        rest = {k: v for k, v in table.items() if k != "after_trial"}
        if rest.get("kind") == STUCK:
            for key in rest:
                if key not in ("kind", "sensor", "value"):
                    raise ConfigError(
                        f"{at} has an unknown key {key!r}; allowed: after_trial, kind, sensor, "
                        "value"
                    )
            name = rest.get("sensor")
            if not isinstance(name, str) or not name:
                raise ConfigError(f'{at} needs sensor = "NAME" (the sensor that sticks)')
            kind = STUCK
        else:
            kind, name = parse_head(at, rest, "value")
        value = rest.get("value")
        low, high = (0, max_lag) if kind == "sensor_lag" else _BOUNDS[kind]
        integer = kind == "sensor_lag"
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and math.isfinite(value) and low <= value <= high
        if not ok or (integer and not isinstance(value, int)):
            what = "a whole number" if integer else "a number"
            raise ConfigError(f"{at} value must be {what} in [{low:g}, {high:g}], got {value!r}")
        out.append(Event(after, kind, name, float(value)))
    return tuple(sorted(out, key=lambda e: e.after))


def happened(events: tuple[Event, ...], trial: int) -> list[Event]:
    """The events trial ``trial`` (from 1) sees, in the order they happened."""
    return [e for e in events if e.after < trial]


def stuck_sensors(robot: Robot, events: list[Event], where: str) -> tuple[tuple[str, float], ...]:
    """The (sensor, value) pairs the events leave stuck, for `Robot.stuck` (empty: none).

    Raises:
        ConfigError: for a sensor the network does not read, or a touch value not 0 or 1.
    """
    wiring = robot.wiring
    stuck: dict[str, float] = {}
    for e in events:
        if e.kind != STUCK:
            continue
        if e.name not in wiring.sensor_names:
            raise ConfigError(
                f"{where} [[target.events]]: sensor {e.name!r} is not read by the network "
                f"(it reads {', '.join(wiring.sensor_names)})"
            )
        inputs = wiring.in_sensor == wiring.sensor_names.index(e.name)
        if (wiring.in_kind[inputs] == IN_TOUCH).any() and e.value not in (0.0, 1.0):
            raise ConfigError(
                f"{where} [[target.events]]: touch sensor {e.name!r} sticks at 0 or 1, "
                f"got {e.value:g}"
            )
        stuck[e.name] = e.value
    return tuple(stuck.items())
