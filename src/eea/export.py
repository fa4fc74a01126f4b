"""``eea export RUN_DIR --out FILE.xml``: a pass's estimated simulator as standalone MJCF.

The file is the run's robot with the estimate of that pass written into it: each of the
nine bodies gets an explicit ``<inertial>`` with the estimated mass and the default
inertia scaled by the same factor (exactly what the engines simulate), at full double
precision. MuJoCo has no notion of the project's sensor lag (a whole number of control
steps by which the delivered value trails the raw one, 0 before the first arrival, with
touch read one physics step late: docs/spec.md §3), and its own sensor ``delay`` works in
simulated time with its own sampling, so the lags are written as custom data
(``<numeric name="eea_lags">``, steps, in the order of the ``eea_sensors`` text) for a
controller to apply, as `run_controller` does. A header comment names the run, the pass
and the configuration.

`run_controller` steps a model with plain MuJoCo and a 68-weight controller applied in
Python with the project's sensor convention and the compiled engine's arithmetic (the same
summation order and libm's tanh through `math.tanh`), so a pass's controller in the
exported model retraces the run's own simulated twin.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from eea.config import config_toml
from eea.controller import N_HIDDEN, N_INPUTS, N_OUTPUTS
from eea.robot import ANGLE_SCALE, BODY_NAMES, N_TOUCH, SENSOR_NAMES, Robot, build_robot
from eea.runner import read_run
from eea.simparams import scaled_inertia
from eea.store import finished_pass, load_pass


def _f(x: float) -> str:
    return repr(float(x))


def estimated_mjcf(robot: Robot, masses: np.ndarray, lags: np.ndarray, header: str) -> str:
    """The robot's MJCF with these masses and lags written in.

    Args:
        robot: the robot (its default model gives the inertial frames).
        masses: (9,) absolute masses of bodies 1-9 (kg).
        lags: (8,) lags of sensors T1-T4, A1-A4 (control steps).
        header: text of the comment placed first in the document.

    Returns:
        The MJCF document.
    """
    root = ET.fromstring(robot.mjcf)
    model = robot.model
    inertia = scaled_inertia(robot, np.asarray(masses, dtype=np.float64)[None])[0]
    bodies = {b.get("name"): b for b in root.iter("body")}
    for k, name in enumerate(BODY_NAMES):
        i = int(robot.body_ids[k])
        element = ET.Element(
            "inertial",
            pos=" ".join(_f(v) for v in model.body_ipos[i]),
            quat=" ".join(_f(v) for v in model.body_iquat[i]),
            mass=_f(masses[k]),
            diaginertia=" ".join(_f(v) for v in inertia[k]),
        )
        bodies[name].insert(0, element)
    custom = ET.SubElement(root, "custom")
    ET.SubElement(custom, "numeric", name="eea_lags", data=" ".join(str(int(x)) for x in lags))
    ET.SubElement(custom, "numeric", name="eea_substeps", data=str(robot.spec.substeps))
    ET.SubElement(custom, "text", name="eea_sensors", data=" ".join(SENSOR_NAMES))
    body = ET.tostring(root, encoding="unicode")
    safe = header.replace("--", "- -")
    return f"<!--\n{safe}\n-->\n{body}\n"


def export_pass(out: Path, pass_index: int | None = None) -> tuple[str, int]:
    """The estimated simulator after a pass of a run, as MJCF.

    Args:
        out: the run directory.
        pass_index: the pass (default: the last finished).

    Returns:
        ``(document, pass)``.

    Raises:
        RunDirError: if the run has no such pass.
    """
    config, meta, _ = read_run(out)
    p = finished_pass(out, pass_index)
    arrays = load_pass(out, p)
    robot = build_robot(config.robot)
    masses = robot.default_masses + arrays["mass_increases"]
    header = "\n".join(
        [
            f"eea: the estimated simulator after pass {p} of run {out.resolve()}",
            f"(target: {meta['target']}). Body masses and inertias as estimated; the",
            "sensor lags (control steps) are the custom numeric eea_lags, in the order of",
            "the custom text eea_sensors: MuJoCo's own sensor delay works in simulated",
            "time, not in the project's control steps (see eea.export).",
            "The run's configuration:",
            config_toml(config),
        ]
    )
    return estimated_mjcf(robot, masses, arrays["lags"], header), p


def lags_of(model: mujoco.MjModel) -> tuple[np.ndarray, int]:
    """The lags (8,) and physics steps per control step an exported model carries."""
    lags = np.rint(model.numeric("eea_lags").data).astype(np.int64)
    return lags, int(model.numeric("eea_substeps").data[0])


def run_controller(
    model: mujoco.MjModel,
    genome: np.ndarray,
    lags: np.ndarray,
    steps: int,
    substeps: int = 1,
    on_step: Callable[[int, mujoco.MjData], None] | None = None,
) -> np.ndarray:
    """Run a 68-weight controller on a model with plain MuJoCo; return the COM path.

    The sensor convention of docs/spec.md §3 (touch from the previous physics step, hip
    angles of the current state, each delayed by its lag), starting from keyframe
    ``stand``, ``substeps`` physics steps per control step.

    Args:
        model: an eea robot (the built-in quadruped or an exported file).
        genome: (68,) the controller.
        lags: (8,) sensor lags (steps).
        steps: control steps.
        substeps: physics steps per control step (an exported file's ``eea_substeps``).
        on_step: called as ``on_step(t, data)`` right after the physics step of control
            step t, when ``data``'s positions and ``subtree_com`` still describe state t
            (what a renderer should draw for that step).

    Returns:
        (steps + 1, 3) centre of mass of the torso's subtree, states 0..steps.
    """
    w = [float(x) for x in np.asarray(genome, dtype=np.float64).ravel()]
    w_in, w_b1, w_rec = w[0:24], w[24:27], w[27:36]
    w_out, w_b2 = w[36:60], w[60:68]
    data = mujoco.MjData(model)
    touch = [model.sensor(n).adr[0] for n in SENSOR_NAMES[:N_TOUCH]]
    hips = [model.joint(f"hip_{leg}").qposadr[0] for leg in ("front", "back", "left", "right")]
    root = model.body("torso").id
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    first_touch = [float(data.sensordata[a]) for a in touch]
    com = np.empty((steps + 1, 3))
    com[0] = data.subtree_com[root]
    raw: list[list[float]] = []
    h = [0.0] * N_HIDDEN
    for t in range(steps):
        r = [
            1.0 if (first_touch[j] if t == 0 else data.sensordata[touch[j]]) > 0 else 0.0
            for j in range(N_TOUCH)
        ]
        for a in hips:
            v = data.qpos[a] / ANGLE_SCALE
            r.append(-1.0 if v < -1.0 else (1.0 if v > 1.0 else float(v)))
        raw.append(r)
        x = [raw[t - int(lags[j])][j] if t >= lags[j] else 0.0 for j in range(N_INPUTS)]
        hn = []
        for i in range(N_HIDDEN):
            s = 0.0
            for j in range(N_INPUTS):
                s += w_in[i * N_INPUTS + j] * x[j]
            s += w_b1[i]
            q = 0.0
            for j in range(N_HIDDEN):
                q += w_rec[i * N_HIDDEN + j] * h[j]
            hn.append(math.tanh(s + q))
        h = hn
        for i in range(N_OUTPUTS):
            s = 0.0
            for j in range(N_HIDDEN):
                s += w_out[i * N_HIDDEN + j] * h[j]
            data.ctrl[i] = math.tanh(s + w_b2[i]) * ANGLE_SCALE
        mujoco.mj_step(model, data)
        com[t] = data.subtree_com[root]  # after mj_step: the state before the step
        if on_step is not None:
            on_step(t, data)
        for _ in range(substeps - 1):
            mujoco.mj_step(model, data)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    com[steps] = data.subtree_com[root]
    return com
