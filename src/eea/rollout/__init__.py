"""Batched closed-loop rollouts: everything that knows how MuJoCo is stepped.

Two engines implement one `Engine` protocol with one sensor convention (`base`):
`CEngine`, compiled at install time, and `NumpyEngine`, the reference. `make_engine`
picks one.

Layer 2: may import `eea.errors`, `eea.robot`, MuJoCo and NumPy.
"""

from __future__ import annotations

import warnings

from eea.rollout.base import Engine, Perturbation, RolloutResult, apply_lags, default_threads
from eea.rollout.c_engine import CEngine, load_error, quiet_mujoco_warnings
from eea.rollout.numpy_engine import NumpyEngine

ENGINES = ("auto", "c", "numpy")

_fallback_warned = False


def make_engine(name: str = "auto", threads: int = 0) -> Engine:
    """An engine by name.

    Args:
        name: ``c``, ``numpy``, or ``auto``: the compiled engine where it loads, else the
            NumPy engine with a warning, given once per process.
        threads: threads (0: every core).

    Raises:
        ValueError: for an unknown name.
        RuntimeError: for ``c`` when the compiled engine is unavailable.
    """
    global _fallback_warned
    if name == "numpy":
        return NumpyEngine(threads)
    if name == "c":
        return CEngine(threads)
    if name != "auto":
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {name!r}")
    why = load_error()
    if not why:
        return CEngine(threads)
    if not _fallback_warned:
        _fallback_warned = True
        warnings.warn(
            f"{why}; using the NumPy engine instead (same results up to rounding, slower)",
            RuntimeWarning,
            stacklevel=2,
        )
    return NumpyEngine(threads)


__all__ = [
    "ENGINES",
    "CEngine",
    "Engine",
    "NumpyEngine",
    "Perturbation",
    "RolloutResult",
    "apply_lags",
    "default_threads",
    "load_error",
    "quiet_mujoco_warnings",
    "make_engine",
]
