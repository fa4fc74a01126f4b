"""Which geoms a friction names, and which of their contacts a friction can reach.

A friction parameter (``geom_friction``, `eea.robot.parameters`) names one geom, several
(a list, or a ``fnmatch`` pattern) or every geom (``"*"``), and writes one value into all
of them. MuJoCo gives a contact the friction of its geom of higher contact priority (the
larger of the two where they are equal), and a contact whose condim is 1 no friction:
`friction_notes` says where a declared friction is never used.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable
from typing import Protocol

import mujoco

EVERY_GEOM = "*"
"""The geom name of a friction parameter that sets every geom."""
GEOM_LIST = "|"
"""What joins the names of a friction parameter over several geoms (``geom = [...]``)."""


def geom_ids(model: mujoco.MjModel, name: str) -> list[int]:
    """The geoms a friction parameter's name covers, in model order.

    The name is names joined by ``|``, each a geom's name or a pattern (``fnmatch``:
    ``*``, ``?``, ``[...]``).

    Raises:
        ValueError: for a name or pattern that matches no geom of the model.
    """
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)
    ]
    if name == EVERY_GEOM:
        return list(range(model.ngeom))
    chosen: set[int] = set()
    for part in name.split(GEOM_LIST):
        hits = [g for g, n in enumerate(names) if n and fnmatch.fnmatchcase(n, part)]
        if not hits:
            shown = ", ".join(n for n in names if n) or "none named"
            raise ValueError(f"geom {part!r} is not in the robot's model (its geoms: {shown})")
        chosen.update(hits)
    return sorted(chosen)


class Named(Protocol):
    """A model field: its parameter kind and the name it changes."""

    kind: str
    name: str


def _collide(model: mujoco.MjModel, a: int, b: int) -> bool:
    """Whether two geoms of different bodies can touch (their contype and conaffinity)."""
    if model.geom_bodyid[a] == model.geom_bodyid[b]:
        return False
    ca, cb = model.geom_contype, model.geom_conaffinity
    return bool((ca[a] & cb[b]) or (ca[b] & cb[a]))


def friction_notes(model: mujoco.MjModel, fields: Iterable[Named]) -> list[str]:
    """One line for each friction parameter that some of its geoms' contacts never use.

    MuJoCo gives a contact the friction of the geom of higher contact priority (else the
    larger of the two), and a contact whose geoms' condim is 1 no friction at all: a
    friction declared on the floor is then unreachable for feet of higher priority.
    """
    notes = []
    for f in fields:
        if f.kind != "geom_friction" or f.name == EVERY_GEOM:
            continue
        own = set(geom_ids(model, f.name))
        others, frictionless = set(), set()
        for g in own:
            for p in range(model.ngeom):
                if p in own or not _collide(model, g, p):
                    continue
                pg, pp = int(model.geom_priority[g]), int(model.geom_priority[p])
                condim = int(
                    model.geom_condim[p if pp > pg else g]
                    if pp != pg
                    else max(model.geom_condim[g], model.geom_condim[p])
                )
                if pp > pg:
                    others.add(p)
                elif condim == 1:
                    frictionless.add(p)
        name = lambda g: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom {g}"  # noqa: E731
        if others:
            notes.append(
                f"geom_friction of {f.name!r} is unreachable where it touches "
                f"{', '.join(sorted(map(name, others)))}: their higher contact priority gives "
                "those contacts their own friction; declare the friction on them"
            )
        if frictionless:
            notes.append(
                f"geom_friction of {f.name!r} does nothing where it touches "
                f"{', '.join(sorted(map(name, frictionless)))}: those contacts have condim 1, "
                "no friction"
            )
    return notes
