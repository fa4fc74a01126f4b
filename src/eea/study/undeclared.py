"""Hidden targets that differ where nobody declared: the family ``undeclared``.

A real robot differs from its model in ways no ``[[estimation.parameters]]`` names: its
servos are weaker or softer, its joints have armature and dry friction, its contacts are
softer. Target k of `draw_undeclared_targets` is the sparse in-family target k
(`eea.study.random_targets.draw_sparse_targets`: 1-3 declared unknowns changed) with
1-2 differences from `LIBRARY` on top (``[[target.model]]`` tables, `eea.robot.reality`),
each on every entity of its kind or on one of them, its value drawn uniformly from the
library's range. The oracle explores in the target's own robot.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from eea.cycle.problem import Problem
from eea.robot.reality import Change, entities, model_value
from eea.runs.targets import TargetSpec
from eea.study.random_targets import draw_sparse_targets

UNDECLARED_CHANGED = (1, 2)
"""How many undeclared differences a target has, at least and at most."""
LIBRARY: dict[str, tuple[float, float, bool]] = {
    # kind: (low, high, a factor of the model's own value)
    "servo_kp": (0.6, 0.9, True),  # weaker servos
    "servo_kv": (0.5, 2.0, True),  # softer or stiffer damping
    "joint_armature": (0.005, 0.05, False),  # kg m^2, the model has none
    "joint_frictionloss": (0.05, 0.4, False),  # N m of dry friction
    "geom_solref": (0.03, 0.06, False),  # contact time constant (s; MuJoCo's 0.02)
}
"""The undeclared differences drawn, with the ranges of their values."""


def draw_changes(problem: Problem, rng: np.random.Generator) -> tuple[Change, ...]:
    """1-2 undeclared differences of `LIBRARY` on ``problem``'s robot, drawn from ``rng``.

    Each kind at most once; its entities all (``"*"``) or one, with even odds; a kind the
    robot has no entity for (servos on a torque-motor robot, a servo with no damping) is
    never drawn.
    """
    model = problem.robot.model
    kinds = []
    for kind in LIBRARY:
        names = entities(model, kind)
        if names and (not LIBRARY[kind][2] or model_value(model, kind, names) > 0):
            kinds.append(kind)
    low, high = UNDECLARED_CHANGED
    count = int(rng.integers(low, min(high, len(kinds)) + 1))
    out = []
    for kind in sorted(rng.choice(kinds, size=count, replace=False), key=kinds.index):
        names = entities(model, str(kind))
        one = len(names) > 1 and bool(rng.integers(2))
        name = str(rng.choice(names)) if one else "*"
        lo, hi, factor = LIBRARY[str(kind)]
        value = float(rng.uniform(lo, hi))
        if factor:
            value *= model_value(model, str(kind), names if name == "*" else [name])
        shape = (value, 1.0) if kind == "geom_solref" else (value,)
        out.append(Change(str(kind), name, shape))
    return tuple(out)


def draw_undeclared_targets(problem: Problem, n: int, seed: int) -> list[TargetSpec]:
    """``n`` hidden targets: sparse in-family targets with undeclared differences on top.

    Target k's declared part is `draw_sparse_targets`'s target k (same ``seed``); its
    differences come from ``SeedSequence(seed, spawn_key=(k, 1))`` (`draw_changes`).

    Returns:
        Targets named ``undeclared_{seed}_{k:03d}``, target k the same whatever ``n``.
    """
    out = []
    for k, sparse in enumerate(draw_sparse_targets(problem, n, seed)):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k, 1)))
        name = f"undeclared_{seed}_{k:03d}"
        out.append(dataclasses.replace(sparse, name=name, changes=draw_changes(problem, rng)))
    return out
