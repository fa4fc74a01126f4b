"""A diagnosis: the single change of the robot that best explains the trials after a change.

Made by `eea.cycle.diagnosis`; kept in the cycle's state (`eea.cycle.state`) between passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

STUCK = "sensor_stuck"
"""The kind of a stuck sensor: a target event's and a diagnosis's (not a parameter kind)."""

ENVIRONMENT = ("geom_friction", "geom_solref")
"""Kinds whose change is the environment's (the contacts with the floor), not the body's."""


def environment(kind: str) -> bool:
    """Whether a diagnosis of this kind names a change of the environment."""
    return kind in ENVIRONMENT


def heading(kind: str) -> str:
    """How a diagnosis of this kind is introduced: ``the floor changed`` or ``what broke``."""
    return "the floor changed" if environment(kind) else "what broke"


@dataclass(frozen=True)
class Diagnosis:
    """The single change that best explains the trials after a change.

    Attributes:
        kind: a parameter kind (`eea.robot.parameters.KINDS`) or ``sensor_stuck``.
        name: the body, sensor, geom, actuator or joint it names.
        value: its value (the kind's unit: a gain factor, kg added, a friction, a stuck
            reading, ...).
        low: the smallest value that fits within the tolerance of the best (its spread).
        high: the largest.
        fitness: how well the changed estimate reproduces the trials after the change
            (NaN for a stuck sensor: read off the recordings).
        unchanged: how well the estimate before the change does.
    """

    kind: str
    name: str
    value: float
    low: float
    high: float
    fitness: float = math.nan
    unchanged: float = math.nan

    @property
    def environment(self) -> bool:
        """Whether it names the world the robot walks on (`environment`), not the robot."""
        return environment(self.kind)

    def said(self) -> str:
        """The status line's words: ``what broke: ...`` or ``the floor changed: ...``."""
        return f"{heading(self.kind)}: {self.text()}"

    def text(self) -> str:
        """One line, no commas: ``actuator_gain knee_back 0 (0..0.05; fit 0.9983 from 0.9412)``."""
        head = f"{self.kind} {self.name} {self.value:.3g}"
        if self.kind == STUCK:
            return head
        return (
            f"{head} ({self.low:.3g}..{self.high:.3g}; fit {self.fitness:.4f} "
            f"from {self.unchanged:.4f})"
        )
