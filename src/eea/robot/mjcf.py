"""A robot from an MJCF file (``[robot] mjcf``): its text kept, its start state a keyframe.

The file's text is compiled as written (numbers at their own precision), its asset
folders made absolute so that the text compiles on its own; a settled start is added as
keyframe `START_KEY` at full precision (docs/spec.md §13).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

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
    if root.find(".//include") is not None:
        raise WiringError(
            f"config [robot] mjcf: {str(path)!r} uses <include>; merge it into one file"
        )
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
    text = _mjcf_text(path)
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as err:
        first = (str(err).strip().splitlines() or ["invalid model"])[0]
        raise WiringError(f"config [robot] mjcf: cannot compile {str(path)!r}: {first}") from None
    if spec.start != "settle":
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, spec.start) < 0:
            raise WiringError(
                f"config [robot] start must be settle or a keyframe of the file, got {spec.start!r}"
            )
        robot = Robot(spec, text, hidden, spec.start)
    else:
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, nstep=SETTLE_STEPS)
        if not np.isfinite(data.qpos).all():
            raise WiringError(f"config [robot] start: {str(path)!r} does not settle (unstable)")
        robot = Robot(spec, _with_key(text, START_KEY, data.qpos), hidden, START_KEY)
    robot.wiring  # noqa: B018 - refuse a bad description now, not at the first rollout
    return robot
