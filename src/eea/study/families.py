"""The benchmarks' families of hidden targets, each drawn as ``draw(problem, n, seed)``."""

from __future__ import annotations

from collections.abc import Callable

from eea.cycle.problem import Problem
from eea.runs.targets import TargetSpec
from eea.study.random_targets import draw_sparse_targets, draw_targets
from eea.study.undeclared import draw_undeclared_targets

FAMILIES: dict[str, Callable[[Problem, int, int], list[TargetSpec]]] = {
    "random": draw_targets,
    "sparse": draw_sparse_targets,
    "undeclared": draw_undeclared_targets,
}
"""``random``: every unknown from the prior; ``sparse``: 1-3 of them, the rest as the model
has them; ``undeclared``: a sparse target with 1-2 differences no unknown names
(`eea.study.undeclared`)."""
