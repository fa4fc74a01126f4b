"""A robot from an MJCF file (``[robot] mjcf``): its text kept, its start state a keyframe.

A file that eea need not change is compiled as written (numbers at their own precision),
its asset folders made absolute so that the text compiles on its own; a file with
``<include>``, missing visual meshes, or sensors and servos declared in the
configuration becomes eea's own copy (`eea.robot.declared`). A settled start is added as
keyframe `START_KEY` at full precision: the state the robot rests in with the commands a
silent network gives (each actuator's command range's middle) (docs/spec.md §13).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from eea.robot.declared import needs_spec, prepare
from eea.robot.model import Robot
from eea.robot.spec import SETTLE_STEPS, RobotSpec
from eea.robot.spec import fmt as _f
from eea.robot.wiring import WiringError

START_KEY = "eea_start"
"""The keyframe a settled MJCF robot starts from (added to a copy of the file)."""


def _mjcf_text(path: Path) -> str:
    """An MJCF file's text, asset folders made absolute so that the text compiles alone.

    Raises:
        WiringError: for a file that cannot be read or parsed, or that includes others.
    """
    try:
        root = ET.fromstring(path.read_text())
    except (OSError, UnicodeDecodeError, ET.ParseError) as err:
        raise WiringError(f"config [robot] mjcf: cannot read {str(path)!r}: {err}") from None
    if root.tag != "mujoco":
        raise WiringError(f"config [robot] mjcf: {str(path)!r} is not an MJCF file (<mujoco>)")
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(root, "compiler")
        root.remove(compiler)
        root.insert(0, compiler)
    for key in ("assetdir", "meshdir", "texturedir"):
        where = compiler.get(key)
        if where is not None:
            compiler.set(key, str((path.parent / where).resolve()))
    if compiler.get("assetdir") is None:
        compiler.set("assetdir", str(path.parent.resolve()))
    return ET.tostring(root, encoding="unicode")


def _with_key(mjcf: str, name: str, qpos: np.ndarray) -> str:
    root = ET.fromstring(mjcf)
    keyframe = root.find("keyframe")
    if keyframe is None:
        keyframe = ET.SubElement(root, "keyframe")
    ET.SubElement(keyframe, "key", name=name, qpos=" ".join(_f(q) for q in qpos))
    return ET.tostring(root, encoding="unicode")


def _with_timestep(mjcf: str, timestep: float) -> str:
    """The document with its physics timestep set (``[robot] timestep`` over the file's)."""
    root = ET.fromstring(mjcf)
    option = root.find("option")
    if option is None:
        option = ET.Element("option")
        root.insert(1, option)
    option.set("timestep", _f(timestep))
    return ET.tostring(root, encoding="unicode")


def _settled(model: mujoco.MjModel, spec: RobotSpec, path: Path) -> np.ndarray:
    """(nq,) where the robot rests after `SETTLE_STEPS` with a silent network's commands.

    A silent network's motor neurons are 0, which the wiring maps onto the middle of each
    actuator's command range: the commands the robot then holds at every step.
    """
    data = mujoco.MjData(model)
    limited = model.actuator_ctrllimited.astype(bool)
    data.ctrl[limited] = model.actuator_ctrlrange[limited].mean(axis=1)
    mujoco.mj_step(model, data, nstep=SETTLE_STEPS)
    if not np.isfinite(data.qpos).all():
        raise WiringError(f"config [robot] start: {str(path)!r} does not settle (unstable)")
    return data.qpos.copy()


def load_mjcf_robot(spec: RobotSpec, hidden: int = 3) -> Robot:
    """A robot from an MJCF file (``spec.mjcf``), with its start state as a keyframe.

    The file's text is kept as written (numbers at their own precision); a settled start
    is added as keyframe `START_KEY` at full precision. The file must be self-contained
    apart from asset files (meshes, textures), which are found next to it.

    Raises:
        WiringError: one line, for a file that cannot be read or compiled, an unknown
            keyframe, a robot that does not settle, or anything `eea.robot.wiring.wire` refuses.
    """
    path = Path(spec.mjcf)
    notes: tuple[str, ...] = ()
    if not path.is_file():
        raise WiringError(f"config [robot] mjcf: cannot read {str(path)!r}: no such file")
    if needs_spec(path, spec):
        prepared = prepare(path, spec)
        text, notes = prepared.text, prepared.notes
    else:
        text = _mjcf_text(path)
    if spec.timestep > 0:
        text = _with_timestep(text, spec.timestep)
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as err:
        first = (str(err).strip().splitlines() or ["invalid model"])[0]
        raise WiringError(f"config [robot] mjcf: cannot compile {str(path)!r}: {first}") from None
    if spec.start != "settle":
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, spec.start) < 0:
            keys = [model.key(k).name for k in range(model.nkey)]
            raise WiringError(
                f"config [robot] start must be settle or a keyframe of the file "
                f"({', '.join(keys) or 'it has none'}), got {spec.start!r}"
            )
        robot = Robot(spec, text, hidden, spec.start, notes)
    else:
        robot = Robot(
            spec, _with_key(text, START_KEY, _settled(model, spec, path)), hidden, START_KEY, notes
        )
    robot.wiring  # noqa: B018 - refuse a bad description now, not at the first rollout
    return robot
