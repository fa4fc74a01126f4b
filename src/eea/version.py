"""The package's version (one place; ``eea --version``, run.json and checkpoints read it)."""

from __future__ import annotations

__version__ = "0.32.0"

LIBRARIES = ("numpy", "scipy", "mujoco", "cmaes")
"""The libraries whose version a run's numbers depend on (to the last digit)."""


def environment() -> dict[str, str]:
    """The Python and library versions that make a run's numbers (run.json records them).

    Same seed, same results holds within one environment; another numpy or MuJoCo may
    round differently, and a run's later passes then diverge from the recorded ones.
    """
    import platform
    from importlib import metadata

    return {"python": platform.python_version()} | {n: metadata.version(n) for n in LIBRARIES}
