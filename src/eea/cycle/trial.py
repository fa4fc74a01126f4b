"""What a target trial is: the `Target` protocol and the `Recording` a trial returns.

The cycle only ever calls `Target.trial` and reads the `Recording` it returns; simulated
targets, target files and target programs live in `eea.runs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from eea.cycle.metrics import FORWARD_X, forward_distance


@dataclass(frozen=True)
class Recording:
    """One target trial.

    Attributes:
        controller: (weights,) the controller genome that was run.
        sensors: (steps, 8) delivered sensor series (T1-T4, A1-A4).
        com: (steps + 1, 3) centre-of-mass path, or None where the target cannot
            measure it.
        forward: (axis, sign) of the forward direction its distance is measured along.
        start: (nq,) the pose the trial started from, as the target measured it (MuJoCo
            ``qpos`` of the robot's model), or None where the target starts from the
            start keyframe itself or does not measure its start.
        fell: the control step at which the robot fell and the trial ended (the health
            rule, `eea.robot.health`, or the robot's own report), -1 where it did not.
    """

    controller: np.ndarray
    sensors: np.ndarray
    com: np.ndarray | None
    forward: tuple[int, float] = FORWARD_X
    start: np.ndarray | None = None
    fell: int = -1

    @property
    def distance(self) -> float:
        """Forward distance travelled (m), up to a fall; NaN without a centre-of-mass path."""
        if self.com is None:
            return math.nan
        return float(forward_distance(self.com, self.forward))

    @property
    def walked(self) -> float:
        """The distance as a walk: NaN for a trial that fell (a fall is never a walk)."""
        return math.nan if self.fell >= 0 else self.distance


class Target(Protocol):
    """Something controllers can be tried on; every call of `trial` is one target trial."""

    trials: int

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run ``controller`` (weights,) for ``steps`` control steps and record it."""
        ...
