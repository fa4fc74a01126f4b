"""The health rule: which states of a robot are falls (``[robot] fall_height``, ``max_tilt``).

Locomotion suites end an episode when the body leaves a healthy range (Gymnasium's
``healthy_z_range`` and ``terminate_when_unhealthy``, dm_control's upright term): a fall
is a failure, never a distance. A state is a fall where the root body (the one whose
subtree's centre of mass is measured, `eea.robot.wiring.Wiring.root`) stands lower than
``fall_height`` times its height in the start state, or where its up axis (the body
frame's z) leans more than ``max_tilt`` degrees from the world's vertical. Both engines
check every state s_0 .. s_steps of a rollout the same way and end the rollout at the
first fall (`eea.rollout.base.RolloutResult.fell`); docs/spec.md §13.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from eea.robot.wiring import WiringError

NEVER = -1
"""``fell`` of a rollout or a trial that did not fall."""


@dataclass(frozen=True)
class Health:
    """The health rule resolved on a robot.

    Attributes:
        on: whether any state can be a fall (False: ``fall_height`` 0 and ``max_tilt`` 180).
        z_min: the root body's height below which a state is a fall (m; -inf: none).
        cos_tilt: the smallest cosine of the root's tilt that is healthy (-inf: none).
        start_height: the root body's height in the start state (m).
        start_tilt: its tilt there (degrees).
    """

    on: bool
    z_min: float
    cos_tilt: float
    start_height: float
    start_tilt: float

    def fallen(self, z: np.ndarray, cos_tilt: np.ndarray) -> np.ndarray:
        """Where states are falls: root heights (m) and cosines of its tilt, any shape."""
        if not self.on:
            return np.zeros(np.shape(z), dtype=bool)
        return (np.asarray(z) < self.z_min) | (np.asarray(cos_tilt) < self.cos_tilt)


def root_pose(model: mujoco.MjModel, qpos: np.ndarray, root: int) -> tuple[float, float]:
    """The root body's height (m) and tilt (degrees) in the state with positions ``qpos``."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return float(data.xpos[root, 2]), tilt_degrees(float(data.xmat[root, 8]))


def tilt_degrees(cos_tilt: float) -> float:
    """The angle (degrees) between a body's up axis and the vertical, from its cosine."""
    return math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt))))


def health_rule(
    model: mujoco.MjModel, qpos: np.ndarray, root: int, fall_height: float, max_tilt: float
) -> Health:
    """The rule for a robot whose every rollout starts from ``qpos``.

    Raises:
        WiringError: where the start state itself is a fall (it would end every rollout at
            its first state), naming the field to change.
    """
    height, tilt = root_pose(model, qpos, root)
    on = fall_height > 0 or max_tilt < 180
    rule = Health(
        on=on,
        z_min=fall_height * height if fall_height > 0 else -math.inf,
        cos_tilt=math.cos(math.radians(max_tilt)) if max_tilt < 180 else -math.inf,
        start_height=height,
        start_tilt=tilt,
    )
    if on and tilt > max_tilt:
        raise WiringError(
            f"config [robot] max_tilt: the start state leans {tilt:.1f} degrees, more than "
            f"max_tilt ({max_tilt:g}): every rollout would start fallen; raise max_tilt or "
            "start from an upright keyframe ([robot] start)"
        )
    if on and fall_height > 0 and height <= 0:
        raise WiringError(
            f"config [robot] fall_height: the root body's start height is {height:.3f} m, "
            "not above the floor, so no share of it can mark a fall; set fall_height = 0"
        )
    return rule
