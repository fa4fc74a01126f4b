"""Edits of a robot's MJCF elements for `eea.outputs.export`: one written field each.

The numbers are written at full double precision (``repr``), so that the file compiles to
the model the engines simulated.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from eea.errors import EeaError
from eea.robot.writes import W_LENGTH_BODY, W_LENGTH_CHILD, W_LENGTH_GEOM, W_LENGTH_SITE


def num(x: float) -> str:
    """A number at full double precision."""
    return repr(float(x))


def fs(values: np.ndarray) -> str:
    """Numbers at full double precision, space-separated."""
    return " ".join(num(v) for v in values)


def elements_in_id_order(root: ET.Element, tag: str = "geom") -> list[ET.Element]:
    """The geom (or site) elements in MuJoCo's numbering: bodies depth first, its own first."""
    out: list[ET.Element] = []

    def visit(body: ET.Element) -> None:
        out.extend(c for c in body if c.tag == tag)
        for child in body:
            if child.tag in ("body", "frame"):
                visit(child)

    world = root.find("worldbody")
    if world is not None:
        visit(world)
    return out


def named(root: ET.Element, tags: tuple[str, ...], name: str) -> ET.Element:
    """The first element of one of ``tags`` named ``name``."""
    for element in root.iter():
        if element.tag in tags and element.get("name") == name:
            return element
    raise EeaError(f"eea export: no <{tags[0]}> named {name!r} in the robot's MJCF")


def element_of(root: ET.Element, model: mujoco.MjModel, tag: str, i: int) -> ET.Element:
    """The element of geom or site ``i`` (``tag``).

    By MuJoCo's numbering where the file holds every one of them as an element, else by
    its name.
    """
    elements = elements_in_id_order(root, tag)
    if len(elements) == (model.ngeom if tag == "geom" else model.nsite):
        return elements[i]
    return named(root, (tag,), getattr(model, tag)(i).name)


def body_element(root: ET.Element, model: mujoco.MjModel, i: int) -> ET.Element:
    """The element of body ``i`` (by name, else by MuJoCo's numbering: document order)."""
    name = model.body(i).name
    if name:
        return named(root, ("body",), name)
    bodies = [b for b in root.iter("body")]  # MuJoCo numbers bodies in document order
    return bodies[i - 1]


def inertial(
    root: ET.Element,
    body: ET.Element,
    mass: float,
    pos: np.ndarray,
    quat: np.ndarray,
    inertia: np.ndarray,
) -> None:
    """Give ``body`` an explicit ``<inertial>``, and make the compiler read it."""
    for old in body.findall("inertial"):
        body.remove(old)
    element = ET.Element(
        "inertial", pos=fs(pos), quat=fs(quat), mass=num(mass), diaginertia=fs(inertia)
    )
    body.insert(0, element)
    for compiler in root.iter("compiler"):
        if compiler.get("inertiafromgeom") == "true":
            compiler.set("inertiafromgeom", "auto")


_ORIENTATION = ("fromto", "axisangle", "euler", "xyaxes", "zaxis", "quat")
_SIZES = {"sphere": 1, "capsule": 2, "cylinder": 2}


def shortened(
    root: ET.Element, model: mujoco.MjModel, written: mujoco.MjModel, code: int, i: int
) -> None:
    """One ``body_length`` write: the written model's values into the element it changes."""
    if code == W_LENGTH_BODY:
        frame = (written.body_ipos[i], written.body_iquat[i], written.body_inertia[i])
        inertial(root, body_element(root, model, i), float(written.body_mass[i]), *frame)
    elif code in (W_LENGTH_GEOM, W_LENGTH_SITE):
        tag = "geom" if code == W_LENGTH_GEOM else "site"
        element = element_of(root, model, tag, i)
        for key in _ORIENTATION:
            element.attrib.pop(key, None)
        kind = int((written.geom_type if tag == "geom" else written.site_type)[i])
        shape = mujoco.mjtGeom(kind).name.removeprefix("mjGEOM_").lower()
        size = getattr(written, f"{tag}_size")[i][: _SIZES.get(shape, 3)]
        element.set("pos", fs(getattr(written, f"{tag}_pos")[i]))
        element.set("quat", fs(getattr(written, f"{tag}_quat")[i]))
        element.set("size", fs(size))
    elif code == W_LENGTH_CHILD:
        body_element(root, model, i).set("pos", fs(written.body_pos[i]))
