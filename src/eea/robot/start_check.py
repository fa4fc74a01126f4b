"""A checked standing start: where a robot starts, what touches the floor, how still it stands.

Every rollout starts from the robot's start state (a settled state or a keyframe). A start
with the robot lying on its trunk is no start for a walk: the report says, from that state,
the root body's height and tilt, which of the robot's bodies touch something outside it
(the floor), what its touch sensors read, and how far its centre of mass drifts in
`DRIFT_SECONDS` under the commands a silent network gives (each actuator's command range's
middle). `check_start` warns, in one line, where the root body (the trunk) touches the
floor at the start, where other bodies than those that carry touch sensors (the feet) do,
and where a silent network falls (`eea model`, and the start of a run, show the report and
the warnings). A crawler may rest on its belly: the start is warned of, not refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from eea.robot.model import Robot
from eea.robot.wiring import IN_TOUCH

DRIFT_SECONDS = 2.0
"""How long a silent network holds the start before the drift is measured (s)."""


@dataclass(frozen=True)
class StartReport:
    """The start state, checked.

    Attributes:
        height: the root body's height (m).
        tilt: its tilt from upright (degrees).
        touching: the robot's bodies that touch something outside it, in body order.
        feet: the bodies that carry the touch sensors the network reads.
        touch: (t,) what the touch inputs read at the start (0 or 1).
        drift: the centre of mass's displacement after `DRIFT_SECONDS` of a silent
            network (m, the length of the 3-vector).
        fell: whether the silent network fell within that time (`eea.robot.health`).
    """

    height: float
    tilt: float
    touching: tuple[str, ...]
    feet: tuple[str, ...]
    touch: tuple[int, ...]
    drift: float
    fell: bool

    def line(self) -> str:
        """The report in one line."""
        touching = ", ".join(self.touching) or "nothing"
        touch = " ".join(str(t) for t in self.touch) or "no touch inputs"
        fell = ", and falls" if self.fell else ""
        return (
            f"start: root {self.height:.3f} m high, tilted {self.tilt:.1f} degrees; touching "
            f"the floor: {touching}; touch inputs {touch}; a silent network drifts "
            f"{self.drift:.3f} m in {DRIFT_SECONDS:g} s{fell}"
        )


def _subtree(model: mujoco.MjModel, root: int) -> set[int]:
    return {b for b in range(model.nbody) if _ancestor(model, b, root)}


def _ancestor(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


def _body(model: mujoco.MjModel, b: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body {b}"


def start_report(robot: Robot) -> StartReport:
    """Check a robot's start state (`StartReport`)."""
    model, wiring = robot.model, robot.wiring
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, robot.stand_key)
    mujoco.mj_forward(model, data)
    own = _subtree(model, wiring.root)
    touching = set()
    for c in data.contact[: data.ncon]:
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        if (b1 in own) != (b2 in own):
            touching.add(b1 if b1 in own else b2)
    touch_adr = wiring.in_adr[wiring.in_kind == IN_TOUCH]
    touch = tuple(int(data.sensordata[a] > 0) for a in touch_adr)
    feet = set()
    for s in range(model.nsensor):
        if int(model.sensor_type[s]) == int(mujoco.mjtSensor.mjSENS_TOUCH):
            feet.add(int(model.site_bodyid[model.sensor_objid[s]]))
    start = data.subtree_com[wiring.root].copy()
    limited = model.actuator_ctrllimited.astype(bool)
    data.ctrl[limited] = model.actuator_ctrlrange[limited].mean(axis=1)
    fell = False
    health = robot.health
    for _ in range(int(round(DRIFT_SECONDS / model.opt.timestep))):
        mujoco.mj_step(model, data)
        b = wiring.root
        fell = fell or bool(health.fallen(data.xpos[b, 2], data.xmat[b, 8]))
    mujoco.mj_forward(model, data)
    drift = float(np.linalg.norm(data.subtree_com[wiring.root] - start))
    return StartReport(
        height=health.start_height,
        tilt=health.start_tilt,
        touching=tuple(_body(model, b) for b in sorted(touching)),
        feet=tuple(_body(model, b) for b in sorted(feet)),
        touch=touch,
        drift=drift,
        fell=fell,
    )


def check_start(robot: Robot) -> tuple[StartReport, list[str]]:
    """The start report, and the warnings it gives (one line each)."""
    report = start_report(robot)
    rooted = _body(robot.model, robot.wiring.root)
    notes = []
    if rooted in report.touching:
        notes.append(
            f"the robot starts with its root body {rooted!r} on the floor: if it is no "
            "crawler, start from a keyframe that stands ([robot] start), or give torque "
            "motors position servos that hold a standing pose ([robot] servo_kp, servo_range)"
        )
    others = [b for b in report.touching if b not in report.feet and b != rooted]
    if others and report.feet:
        notes.append(
            f"at the start {', '.join(others)} touch the floor, besides the feet "
            f"({', '.join(report.feet)}): check [robot] start"
        )
    if report.fell:
        notes.append(
            f"a silent network falls within {DRIFT_SECONDS:g} s of the start: check [robot] "
            "start and the servos"
        )
    return report, notes
