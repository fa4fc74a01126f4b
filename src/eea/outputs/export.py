"""``eea export RUN_DIR --out FILE.xml``: a pass's estimated simulator as standalone MJCF.

The file is the run's robot with the estimate of that pass written into it, every
parameter kind at full double precision, exactly what the engines simulate:

* ``body_mass``: an explicit ``<inertial>`` with the mass and the default inertia scaled
  by the same factor;
* ``geom_friction``: the geom's (or every geom's) ``friction``;
* ``actuator_gain``: ``kp`` of a ``<position>`` servo (``gainprm``/``biasprm`` of a
  ``<general>`` one), else the ``gear``;
* ``actuator_force_limit``: ``forcerange`` and ``forcelimited``;
* ``joint_damping``, ``joint_armature``, ``joint_frictionloss``: the joint's ``damping``,
  ``armature``, ``frictionloss``;
* ``servo_kv``: ``kv`` of a ``<position>`` servo (``biasprm`` of a ``<general>`` one);
* ``geom_solref``: the geom's ``solref`` (its time constant);
* ``body_length``: the body's ``<inertial>``, and the ``pos``, ``size`` and ``quat`` of its
  geoms and sites (``fromto`` dropped) and the ``pos`` of its children, as the engines
  wrote them (an ``inertiafromgeom="true"`` compiler becomes ``"auto"`` wherever an
  ``<inertial>`` is written, so that it is read).

MuJoCo has no notion of the project's sensor lag (a whole number of control steps by
which the delivered value trails the raw one, 0 before the first arrival, with most
sensors read one physics step late: docs/spec.md §3), and its own sensor ``delay`` works in
simulated time with its own sampling, so the lags are written as custom data
(``<numeric name="eea_lags">``, steps, in the order of the ``eea_sensors`` text), with
what else a controller needs to be wired as in the run (``eea_actuators``, ``eea_start``,
``eea_root``, ``eea_forward``, ``eea_scales``, ``eea_hidden``, ``eea_substeps``), for a
controller to apply, as `run_controller` does. A header comment names the run, the pass
and the configuration.

`run_controller` steps a model with plain MuJoCo and a controller applied in Python with
the project's input convention and the compiled engine's arithmetic (the same summation
order and libm's tanh through `math.tanh`), so a pass's controller in the exported model
retraces the run's own simulated twin.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from eea.config import config_toml
from eea.cycle.additions import augmented, parse, text
from eea.errors import EeaError
from eea.outputs.mjcf_edits import (
    body_element,
    element_of,
    fs,
    inertial,
    named,
    num,
    shortened,
)
from eea.robot.controller import Shape
from eea.robot.model import Robot
from eea.robot.quadruped import SENSOR_NAMES
from eea.robot.simparams import SimParams
from eea.robot.wiring import FORWARDS, IN_JOINTPOS, IN_TOUCH, wire
from eea.robot.writes import (
    DOF_FIELDS,
    LENGTH_CODES,
    W_BODY_MASS,
    W_FORCE_LIMIT,
    W_GEAR,
    W_GEOM_FRICTION,
    W_GEOM_SOLREF,
    W_SERVO_GAIN,
    W_SERVO_KV,
)
from eea.runs.pinned import run_problem
from eea.runs.runner import read_run
from eea.runs.store import finished_pass, load_pass, read_passes

_ACTUATOR_TAGS = (
    "general",
    "motor",
    "position",
    "velocity",
    "intvelocity",
    "damper",
    "cylinder",
    "muscle",
    "adhesion",
)


def estimated_mjcf(robot: Robot, sim: SimParams, header: str) -> str:
    """The robot's MJCF with one simulator's field values and lags written in.

    Args:
        robot: the robot (its default model gives the defaults and inertial frames).
        sim: the simulator, batch 1 (its field table and lags).
        header: text of the comment placed first in the document.

    Returns:
        The MJCF document.

    Raises:
        EeaError: for a field the file has no element for.
    """
    root = ET.fromstring(robot.mjcf)
    model = robot.model
    writes = robot.writes(sim.table(robot))
    values = sim.values[0]
    actuator_names = [model.actuator(i).name for i in range(model.nu)]
    written = sim.model(robot) if np.isin(writes.code, LENGTH_CODES).any() else None
    for column, code, i in zip(writes.column, writes.code, writes.index):
        v = float(values[column])
        if code == W_BODY_MASS:
            inertia = model.body_inertia[i] * (v / model.body_mass[i])
            frame = (model.body_ipos[i], model.body_iquat[i])
            inertial(root, body_element(root, model, int(i)), v, *frame, inertia)
        elif code in LENGTH_CODES:
            shortened(root, model, written, int(code), int(i))
        elif code in (W_GEOM_FRICTION, W_GEOM_SOLREF):
            geom = element_of(root, model, "geom", int(i))
            attribute = "friction" if code == W_GEOM_FRICTION else "solref"
            numbers = getattr(model, f"geom_{attribute}")[i].copy()
            numbers[0] = v
            geom.set(attribute, fs(numbers))
        elif code in (W_SERVO_GAIN, W_GEAR, W_FORCE_LIMIT, W_SERVO_KV):
            act = named(root, _ACTUATOR_TAGS, actuator_names[int(i)])
            if code == W_SERVO_KV:
                if act.tag == "position":
                    act.set("kv", num(v))
                else:
                    bias = model.actuator_biasprm[i].copy()
                    bias[2] = -v
                    act.set("biasprm", fs(bias))
            elif code == W_FORCE_LIMIT:
                act.set("forcelimited", "true")
                act.set("forcerange", f"{num(-v)} {num(v)}")
            elif code == W_GEAR:
                gear = model.actuator_gear[i].copy()
                gear[0] = gear[0] * v
                act.set("gear", fs(gear))
            elif act.tag in ("position", "intvelocity"):
                act.set("kp", num(model.actuator_gainprm[i, 0] * v))
            elif act.tag == "general":
                gain, bias = model.actuator_gainprm[i].copy(), model.actuator_biasprm[i].copy()
                gain[0], bias[1] = gain[0] * v, bias[1] * v
                act.set("gainprm", fs(gain))
                act.set("biasprm", fs(bias))
            else:
                raise EeaError(f"eea export cannot write the gain of a <{act.tag}> actuator")
        elif code in DOF_FIELDS:
            joint = named(root, ("joint",), model.joint(int(model.dof_jntid[i])).name)
            joint.set(DOF_FIELDS[int(code)].removeprefix("dof_"), num(v))
    w = robot.wiring
    s = robot.spec
    custom = ET.SubElement(root, "custom")
    numeric = {
        "eea_lags": " ".join(str(int(x)) for x in sim.lags[0]),
        "eea_substeps": str(s.substeps),
        "eea_hidden": str(robot.hidden),
        "eea_scales": fs(np.array(list(s.scales.values()))),
    }
    for name, data in numeric.items():
        ET.SubElement(custom, "numeric", name=name, data=data)
    texts = {
        "eea_sensors": " ".join(w.sensor_names),
        "eea_actuators": " ".join(w.actuator_names),
        "eea_start": robot.start_key,
        "eea_root": model.body(w.root).name,
        "eea_forward": s.forward,
    }
    for name, data in texts.items():
        ET.SubElement(custom, "text", name=name, data=data)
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
    problem = run_problem(out, config, meta)
    added = parse(read_passes(out)[p - 1].get("added"))  # found missing before pass p ended
    problem = augmented(problem, added)
    robot, space = problem.robot, problem.space
    sim = space.simulators(arrays["estimate"])
    header = "\n".join(
        [
            f"eea: the estimated simulator after pass {p} of run {out.resolve()}",
            f"(target: {meta['target']}). Estimated values written in: "
            + ", ".join(space.names)
            + (f"; differences nobody declared, found missing: {text(added)}" if added else "")
            + ". The",
            "sensor lags (control steps) are the custom numeric eea_lags, in the order of",
            "the custom text eea_sensors: MuJoCo's own sensor delay works in simulated",
            "time, not in the project's control steps (see eea.outputs.export).",
            "The run's configuration:",
            config_toml(config),
        ]
    )
    return estimated_mjcf(robot, sim, header), p


def _text(model: mujoco.MjModel, name: str, default: str) -> str:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, name)
    if i < 0:
        return default
    adr, size = int(model.text_adr[i]), int(model.text_size[i])
    return bytes(model.text_data[adr : adr + size]).rstrip(b"\x00").decode()


def _numeric(model: mujoco.MjModel, name: str, default: list[float]) -> np.ndarray:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    return np.asarray(model.numeric(i).data if i >= 0 else default, dtype=np.float64)


def lags_of(model: mujoco.MjModel) -> tuple[np.ndarray, int]:
    """The lags (s,) and physics steps per control step an exported model carries."""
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
    """Run a controller on a model with plain MuJoCo; return the centre-of-mass path.

    The input convention of docs/spec.md §3 (`eea.robot.wiring`), wired as the model's custom
    ``eea_*`` data say (the quadruped's sensors, actuators and ``stand`` keyframe where
    they are absent), each input delayed by its sensor's lag, ``substeps`` physics steps
    per control step.

    Args:
        model: an eea robot (the built-in quadruped or an exported file).
        genome: (weights,) the controller.
        lags: (s,) sensor lags (steps).
        steps: control steps.
        substeps: physics steps per control step (an exported file's ``eea_substeps``).
        on_step: called as ``on_step(t, data)`` right after the physics step of control
            step t, when ``data``'s positions and ``subtree_com`` still describe state t
            (what a renderer should draw for that step).

    Returns:
        (steps + 1, 3) centre of mass of the root's subtree, states 0..steps.
    """
    sensors = tuple(_text(model, "eea_sensors", " ".join(SENSOR_NAMES)).split())
    actuators = tuple(_text(model, "eea_actuators", "").split())
    forward = _text(model, "eea_forward", "x")
    scales = dict(
        zip(
            ("jointvel", "framepos", "accelerometer", "gyro"),
            _numeric(model, "eea_scales", [0.1, 1.0, 0.05, 0.2]),
        )
    )
    root_name = _text(model, "eea_root", "torso")
    w = wire(model, sensors, actuators, root_name, forward if forward in FORWARDS else "x", scales)
    hidden = int(_numeric(model, "eea_hidden", [3])[0])
    shape = Shape(w.n_inputs, hidden, w.n_outputs)
    weights = [float(x) for x in np.asarray(genome, dtype=np.float64).ravel()]
    if len(weights) != shape.weights:
        raise ValueError(f"the controller must have {shape.weights} weights, got {len(weights)}")
    off = {k: v[0] for k, v in shape.offsets().items()}
    ni, nh, no = shape.inputs, shape.hidden, shape.outputs
    kind, adr = [int(k) for k in w.in_kind], [int(a) for a in w.in_adr]
    offset, scale = [float(v) for v in w.in_offset], [float(v) for v in w.in_scale]
    owner = [int(s) for s in w.in_sensor]
    centre, half = [float(v) for v in w.act_centre], [float(v) for v in w.act_half]
    act = [int(a) for a in w.act_id]
    data = mujoco.MjData(model)
    key = _text(model, "eea_start", "stand")
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    mujoco.mj_forward(model, data)
    first = [0.0 if k == IN_JOINTPOS else float(data.sensordata[a]) for k, a in zip(kind, adr)]
    com = np.empty((steps + 1, 3))
    com[0] = data.subtree_com[w.root]
    raw: list[list[float]] = []
    h = [0.0] * nh
    for t in range(steps):
        r = []
        for j in range(ni):
            if kind[j] == IN_JOINTPOS:
                v = (float(data.qpos[adr[j]]) - offset[j]) / scale[j]
            else:
                v = first[j] if t == 0 else float(data.sensordata[adr[j]])
                if kind[j] == IN_TOUCH:
                    r.append(1.0 if v > 0.0 else 0.0)
                    continue
                v = v * scale[j]
            r.append(-1.0 if v < -1.0 else (1.0 if v > 1.0 else v))
        raw.append(r)
        x = [raw[t - int(lags[owner[j]])][j] if t >= lags[owner[j]] else 0.0 for j in range(ni)]
        hn = []
        for i in range(nh):
            s = 0.0
            for j in range(ni):
                s += weights[off["W_in"] + i * ni + j] * x[j]
            s += weights[off["w_b1"] + i]
            q = 0.0
            for j in range(nh):
                q += weights[off["W_rec"] + i * nh + j] * h[j]
            hn.append(math.tanh(s + q))
        h = hn
        for i in range(no):
            s = 0.0
            for j in range(nh):
                s += weights[off["W_out"] + i * nh + j] * h[j]
            u = math.tanh(s + weights[off["w_b2"] + i]) * half[i]
            data.ctrl[act[i]] = u if centre[i] == 0.0 else u + centre[i]
        mujoco.mj_step(model, data)
        com[t] = data.subtree_com[w.root]  # after mj_step: the state before the step
        if on_step is not None:
            on_step(t, data)
        for _ in range(substeps - 1):
            mujoco.mj_step(model, data)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    com[steps] = data.subtree_com[w.root]
    return com
