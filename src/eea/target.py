"""Targets: the robot that controllers are tried on, one counted trial at a time.

The algorithm only ever calls `Target.trial` and reads the `Recording` it returns. The
simulated hidden target of the paper is a second simulated robot whose masses and lags
are read from a TOML file::

    [target]
    masses = [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4]   # kg, absolute, bodies 1-9
    lags = [15, 7, 19, 4, 10, 5, 18, 16]                      # steps, sensors T1-T4, A1-A4

Only the target reads those values; ``--target paper`` selects Table 1, shipped with the
package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Protocol

import numpy as np

from eea.config import dump_toml, read_toml
from eea.errors import ConfigError
from eea.metrics import forward_distance
from eea.robot import MAX_MASS, N_BODIES, N_SENSORS, Robot
from eea.rollout import Engine
from eea.simparams import SimParams

BUILTIN_TARGETS = ("paper",)


@dataclass(frozen=True)
class Recording:
    """One target trial.

    Attributes:
        controller: (68,) the controller genome that was run.
        sensors: (steps, 8) delivered sensor series (T1-T4, A1-A4).
        com: (steps + 1, 3) centre-of-mass path, or None where the target cannot
            measure it.
    """

    controller: np.ndarray
    sensors: np.ndarray
    com: np.ndarray | None

    @property
    def distance(self) -> float:
        """Forward distance travelled (m), NaN without a centre-of-mass path."""
        return float(forward_distance(self.com)) if self.com is not None else math.nan


class Target(Protocol):
    """Something controllers can be tried on; every call of `trial` is one target trial."""

    trials: int

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run ``controller`` (68,) for ``steps`` control steps and record it."""
        ...


@dataclass(frozen=True)
class TargetSpec:
    """A simulated target's hidden values.

    Attributes:
        name: where it came from (``paper`` or a file path).
        masses: (9,) absolute masses of bodies 1-9 (kg).
        lags: (8,) lags of sensors T1-T4, A1-A4 (steps).
    """

    name: str
    masses: np.ndarray
    lags: np.ndarray

    def to_toml(self) -> str:
        """The spec as a target file."""
        table = {
            "masses": [float(m) for m in self.masses],
            "lags": [int(x) for x in self.lags],
        }
        return dump_toml({"target": table}, {"target": f"hidden target: {self.name}"})


def parse_target(raw: object, name: str, max_lag: int = 20) -> TargetSpec:
    """Validate a parsed target file.

    Args:
        raw: the parsed TOML document.
        name: where it came from, for messages.
        max_lag: the largest lag allowed.

    Raises:
        ConfigError: naming the field and what is allowed.
    """
    where = f"target {name!r}"
    if not isinstance(raw, dict) or set(raw) != {"target"} or not isinstance(raw["target"], dict):
        raise ConfigError(f"{where} must hold exactly one table [target] with masses and lags")
    table = raw["target"]
    for key in table:
        if key not in ("masses", "lags"):
            raise ConfigError(f"{where} has an unknown key {key!r}; allowed: lags, masses")
    for key in ("masses", "lags"):
        if key not in table:
            raise ConfigError(f"{where} is missing [target] {key}")
    masses, lags = table["masses"], table["lags"]
    if not isinstance(masses, list) or len(masses) != N_BODIES:
        raise ConfigError(f"{where} [target] masses must be a list of {N_BODIES} numbers (kg)")
    for i, m in enumerate(masses):
        ok = isinstance(m, (int, float)) and not isinstance(m, bool) and math.isfinite(m)
        if not ok or m <= 0 or m > MAX_MASS:
            raise ConfigError(
                f"{where} [target] masses[{i}] must be a finite number in (0, {MAX_MASS:g}] kg, "
                f"got {m!r}"
            )
    if not isinstance(lags, list) or len(lags) != N_SENSORS:
        raise ConfigError(f"{where} [target] lags must be a list of {N_SENSORS} whole numbers")
    for i, lag in enumerate(lags):
        if isinstance(lag, bool) or not isinstance(lag, int) or not 0 <= lag <= max_lag:
            raise ConfigError(
                f"{where} [target] lags[{i}] must be a whole number in [0, {max_lag}], got {lag!r}"
            )
    return TargetSpec(name, np.array(masses, dtype=np.float64), np.array(lags, dtype=np.int64))


def load_target(name_or_path: str, max_lag: int = 20) -> TargetSpec:
    """A built-in target by name (``paper``) or a target file by path.

    Raises:
        ConfigError: for an unknown name, an unreadable file or invalid contents.
    """
    if name_or_path in BUILTIN_TARGETS:
        text = resources.files("eea.targets").joinpath(f"{name_or_path}.toml")
        with resources.as_file(text) as path:
            return parse_target(read_toml(path, "target"), name_or_path, max_lag)
    path = Path(name_or_path)
    if not path.exists():
        raise ConfigError(
            f"--target {name_or_path!r} is neither a built-in target "
            f"({', '.join(BUILTIN_TARGETS)}) nor an existing file"
        )
    return parse_target(read_toml(path, "target"), name_or_path, max_lag)


def read_truth(run: Path) -> TargetSpec | None:
    """A run directory's hidden truth (its truth.toml), or None for a target without one.

    Raises:
        ConfigError: if the file is there but unreadable or invalid.
    """
    path = Path(run) / "truth.toml"
    if not path.exists():
        return None
    return parse_target(read_toml(path, "target"), "truth.toml", 10**6)


class SimulatedTarget:
    """A hidden simulated robot: the default robot with other masses and lags.

    It runs through the same engine and code path as every candidate simulator, so a
    candidate with the true values reproduces its recordings exactly.

    Args:
        robot: the robot.
        spec: the hidden values.
        engine: the rollout engine.
    """

    def __init__(self, robot: Robot, spec: TargetSpec, engine: Engine) -> None:
        self.robot = robot
        self.spec = spec
        self.engine = engine
        self.trials = 0
        self._params = SimParams(spec.masses[None], spec.lags[None])

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run one controller (68,) for ``steps`` steps on the hidden robot."""
        controller = np.asarray(controller, dtype=np.float64).reshape(1, -1)
        result = self.engine.rollout(self.robot, self._params, controller, steps)
        self.trials += 1
        return Recording(controller[0].copy(), result.sensors[0], result.com[0])
