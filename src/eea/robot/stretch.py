"""A body made shorter along its segment: the geometry of the ``body_length`` kind.

A lost or shortened lower leg is a body whose segment is shorter than the model's.
The segment runs from the body's origin (its joint) along the unit axis ``u`` to the
farthest of its geoms' centres (a calf's foot, a lower leg's capsule). ``body_length`` is
a factor ``f`` in [`LENGTH_MIN`, 1] on its length: the body is shrunk along ``u``, as a
part that broke off would leave it, everything it carries moving with it:

* every point ``p`` of the body's frame (a geom's or a site's centre, a child body's
  origin, the centre of mass) moves to ``p + (f - 1) (u . p) u``: the joint end stays, the
  far end comes closer;
* a capsule's or cylinder's half-length (a box's or ellipsoid's half-size) along ``u`` is
  multiplied by ``f``; sizes across it are kept, as are spheres (a foot stays a foot);
  the geoms' bounding radii and boxes follow (MuJoCo's broad phase reads them), and a
  body whose geoms MuJoCo sorts in a bounding-volume tree gets nodes that cull nothing
  (the tree's boxes are fixed at compile time; MuJoCo's own bounds test still runs);
* its mass is multiplied by ``f`` (the density kept) and its inertia is that of its
  material shrunk along ``u``: with ``J`` the inertia tensor about the centre of mass and
  ``M = tr(J)/2 - J`` its second moments, ``M`` becomes ``f S M S`` with
  ``S = 1 + (f - 1) u u'``, and the new principal moments and axes are MuJoCo's
  ``mju_eig3`` of ``tr(M) - M``. This is exact for a uniform segment (a cylinder) and
  within its end caps' share for a capsule; an explicit ``<inertial>`` shrinks the same
  way.

A factor of exactly 1 leaves every value as it was, to the bit. Longer segments
(``f > 1``) are not offered: the compiled bounding volumes of the body's neighbours would
no longer contain it. The rule is written twice, with the same operations in the same
order: `apply` here (for `eea.robot.writes.write_model` and the NumPy engine) and
rollout/_lengths.h (the compiled engine).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

LENGTH_MIN = 0.05
"""The shortest segment a ``body_length`` factor gives (0 would leave no mass)."""
NO_CULL = 1e6
"""Half-size (m) of the bounding-volume nodes written for a shortened body: they cull nothing."""
_PARALLEL = 1.0 - 1e-9
_ACROSS = 1e-9

# Write codes of a body_length field (W_LENGTH_* in eea.robot.writes and _fastloop.c).
LENGTH_BODY, LENGTH_GEOM, LENGTH_SITE, LENGTH_CHILD, LENGTH_TREE = 10, 11, 12, 13, 14

_G = mujoco.mjtGeom
_ROUND = (int(_G.mjGEOM_CAPSULE), int(_G.mjGEOM_CYLINDER))
_SOLID = (int(_G.mjGEOM_BOX), int(_G.mjGEOM_ELLIPSOID))


def axis(model: mujoco.MjModel, body: int) -> tuple[float, float, float]:
    """The unit axis of a body's segment: its origin to its farthest geom centre (the first)."""
    first, far, best = int(model.body_geomadr[body]), 0.0, (0.0, 0.0, 0.0)
    for g in range(first, first + int(model.body_geomnum[body])):
        x, y, z = (float(v) for v in model.geom_pos[g])
        d = x * x + y * y + z * z
        if d > far:
            far, best = d, (x, y, z)
    norm = math.sqrt(far)
    return best[0] / norm, best[1] / norm, best[2] / norm


def moved(p: np.ndarray, u: tuple[float, float, float], f: float | np.ndarray) -> np.ndarray:
    """Points ``p`` (..., 3) moved by the shrink ``f`` (scalar or (...,)) along ``u``."""
    t = (f - 1.0) * (u[0] * p[..., 0] + u[1] * p[..., 1] + u[2] * p[..., 2])
    t = np.asarray(t)[..., None]
    return p + t * np.asarray(u)


def _scaled_axis(kind: int, quat: np.ndarray, u: np.ndarray, what: str) -> int:
    """Which size component of a geom or site the shrink scales (-1: none).

    Raises:
        ValueError: for a shape the rule cannot shrink, or one oblique to the axis.
    """
    if kind == int(_G.mjGEOM_SPHERE):
        return -1
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, np.float64))
    along = np.abs(mat.reshape(3, 3).T @ u)  # |local axis . u|, per local axis
    if kind in _ROUND:
        if along[2] >= _PARALLEL:
            return 1
        if along[2] <= _ACROSS:
            return -1
    elif kind in _SOLID and along.max() >= _PARALLEL:
        return int(np.argmax(along))
    elif kind not in _SOLID:
        name = mujoco.mjtGeom(kind).name.removeprefix("mjGEOM_").lower()
        raise ValueError(
            f"{what} is a {name}: body_length shrinks spheres, capsules, cylinders, boxes "
            "and ellipsoids only"
        )
    raise ValueError(
        f"{what} lies oblique to its body's segment axis: body_length cannot shrink it"
    )


def length_writes(model: mujoco.MjModel, body: int) -> list[tuple[int, int, int]]:
    """The writes of one ``body_length`` field: (code, index, aux) each, body first.

    ``aux`` is the size component a geom or site write scales (-1: none); the body's
    own write gets 0 here (`eea.robot.writes.resolve` sets 1 where a ``body_mass`` write
    of the same body comes first: the compiled engine then starts from its mass).

    Raises:
        ValueError: one line, for a body the rule cannot shrink (the world, no mass or
            geoms, every geom at its joint, a mesh or a geom oblique to the segment).
    """
    name = model.body(body).name
    if body == 0 or not model.body_mass[body] > 0.0 or model.body_geomnum[body] == 0:
        raise ValueError(f"body {name!r} has no mass or geoms to shorten")
    geoms = range(
        int(model.body_geomadr[body]), int(model.body_geomadr[body] + model.body_geomnum[body])
    )
    if not any(np.linalg.norm(model.geom_pos[g]) > 1e-9 for g in geoms):
        raise ValueError(f"body {name!r} has every geom at its joint: no segment to shorten")
    u = np.asarray(axis(model, body))
    out = [(LENGTH_BODY, body, 0)]
    for g in geoms:
        what = f"geom {model.geom(g).name or g!r} of body {name!r}"
        kind = int(model.geom_type[g])
        out.append((LENGTH_GEOM, g, _scaled_axis(kind, model.geom_quat[g], u, what)))
    for s in np.flatnonzero(model.site_bodyid == body):
        what = f"site {model.site(int(s)).name or int(s)!r} of body {name!r}"
        kind = int(model.site_type[s])
        out.append((LENGTH_SITE, int(s), _scaled_axis(kind, model.site_quat[s], u, what)))
    out.extend((LENGTH_CHILD, int(c), -1) for c in np.flatnonzero(model.body_parentid == body))
    if model.body_bvhnum[body] > 1:
        out.append((LENGTH_TREE, body, -1))
    return out


def shrunk_inertia(
    inertia: np.ndarray, iquat: np.ndarray, u: tuple[float, float, float], f: float
) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (3,) and their frame (4,) of a body's material shrunk by f along u.

    Args:
        inertia: (3,) the principal moments before (after any ``body_mass`` write).
        iquat: (4,) their frame in the body's.
        u: the segment axis.
        f: the factor.
    """
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(iquat, np.float64))
    r = [float(v) for v in rot]
    d = [float(v) for v in inertia]
    j = [[(r[3 * a] * d[0]) * r[3 * b] + (r[3 * a + 1] * d[1]) * r[3 * b + 1]
          + (r[3 * a + 2] * d[2]) * r[3 * b + 2] for b in range(3)] for a in range(3)]  # fmt: skip
    half = 0.5 * (j[0][0] + j[1][1] + j[2][2])
    m = [[(half if a == b else 0.0) - j[a][b] for b in range(3)] for a in range(3)]
    s = [[(1.0 if a == b else 0.0) + (f - 1.0) * u[a] * u[b] for b in range(3)] for a in range(3)]
    sm = [[s[a][0] * m[0][b] + s[a][1] * m[1][b] + s[a][2] * m[2][b] for b in range(3)]
          for a in range(3)]  # fmt: skip
    m2 = [[f * (sm[a][0] * s[0][b] + sm[a][1] * s[1][b] + sm[a][2] * s[2][b]) for b in range(3)]
          for a in range(3)]  # fmt: skip
    trace = m2[0][0] + m2[1][1] + m2[2][2]
    tensor = np.array([(trace if a == b else 0.0) - m2[a][b] for a in range(3) for b in range(3)])
    moments, vectors, quat = np.empty(3), np.empty(9), np.empty(4)
    mujoco.mju_eig3(moments, vectors, quat, tensor)
    return moments, quat


def apply(
    field: Callable[[str], np.ndarray],
    base: mujoco.MjModel,
    code: int,
    i: int,
    aux: int,
    f: np.ndarray,
) -> None:
    """One ``body_length`` write, the rule above, into n simulations' model fields.

    Args:
        field: the (n, ...) values of a model field being written, by its MjModel name
            (``lambda name: getattr(model, name)[None]`` for one model, a batch's
            ``expand`` for the NumPy engine).
        base: the unchanged model.
        code: the write's code (``LENGTH_*``).
        i: its body, geom or site index.
        aux: the size component it scales (-1: none; `length_writes`); for the body's
            write, whether a ``body_mass`` write of the body came first (the fields then
            hold its mass and inertia; here they always hold the values to start from).
        f: (n,) the factor of each simulation.
    """
    rows = np.flatnonzero(np.asarray(f, dtype=np.float64) != 1.0)  # a factor of 1 writes nothing
    if not len(rows):
        return
    f = np.asarray(f, dtype=np.float64)[rows]
    if code == LENGTH_BODY:
        u = axis(base, i)
        mass, ipos = field("body_mass"), field("body_ipos")
        inertia, iquat = field("body_inertia"), field("body_iquat")
        mass[rows, i] = f * mass[rows, i]
        ipos[rows, i] = moved(base.body_ipos[i], u, f)
        for r, fr in zip(rows, f):
            inertia[r, i], iquat[r, i] = shrunk_inertia(inertia[r, i], iquat[r, i], u, float(fr))
    elif code == LENGTH_GEOM:
        u = axis(base, int(base.geom_bodyid[i]))
        field("geom_pos")[rows, i] = moved(base.geom_pos[i], u, f)
        if aux >= 0:
            kind = int(base.geom_type[i])
            size = field("geom_size")
            size[rows, i, aux] = base.geom_size[i, aux] * f
            s0, s1, s2 = size[rows, i, 0], size[rows, i, 1], size[rows, i, 2]
            rbound, aabb = field("geom_rbound"), field("geom_aabb")
            if kind == int(_G.mjGEOM_CAPSULE):
                rbound[rows, i] = s0 + s1
                aabb[rows, i, 5] = s1 + s0
            elif kind == int(_G.mjGEOM_CYLINDER):
                rbound[rows, i] = np.sqrt(s0 * s0 + s1 * s1)
                aabb[rows, i, 5] = s1
            else:
                if kind == int(_G.mjGEOM_BOX):
                    rbound[rows, i] = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
                else:  # ellipsoid
                    rbound[rows, i] = np.maximum(np.maximum(s0, s1), s2)
                aabb[rows, i, 3 + aux] = size[rows, i, aux]
    elif code == LENGTH_SITE:
        u = axis(base, int(base.site_bodyid[i]))
        field("site_pos")[rows, i] = moved(base.site_pos[i], u, f)
        if aux >= 0:
            field("site_size")[rows, i, aux] = base.site_size[i, aux] * f
    elif code == LENGTH_CHILD:
        u = axis(base, int(base.body_parentid[i]))
        field("body_pos")[rows, i] = moved(base.body_pos[i], u, f)
    else:  # LENGTH_TREE
        adr, num = int(base.body_bvhadr[i]), int(base.body_bvhnum[i])
        tree = field("bvh_aabb")
        for r in rows:
            tree[r, adr : adr + num] = (0.0, 0.0, 0.0, NO_CULL, NO_CULL, NO_CULL)
