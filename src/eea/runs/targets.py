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

import numpy as np

from eea.config.toml_io import dump_toml, read_toml, toml_value
from eea.cycle.trial import Recording
from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import ENTITY, MAX_MASS, PARAMETER_BOUNDS, Field, parse_head
from eea.robot.reality import Change, parse_changes, reality
from eea.robot.simparams import EstimationSpace, SimParams
from eea.robot.writes import default_values
from eea.rollout import Engine, NumpyEngine
from eea.runs.events import STUCK, Event, happened, parse_events, stuck_sensors
from eea.runs.target_noise import NoiseSpec, draw_noise, parse_noise

BUILTIN_TARGETS = ("paper",)


@dataclass(frozen=True)
class TargetSpec:
    """A simulated target's hidden values.

    Attributes:
        name: where it came from (``paper`` or a file path).
        masses: (b,) absolute masses of the robot's mass bodies (bodies 1-9 of the
            quadruped, kg), or None to keep the defaults.
        lags: (s,) lags of the wired sensors (T1-T4, A1-A4), or None for no lags.
        parameters: further hidden values, ``(kind, name, value)`` in the words of
            `eea.robot.parameters` (a ``body_mass`` value is kg added to the default), applied
            after ``masses`` and ``lags``; they may change things the estimation does not
            model.
        noise: trial-to-trial variation (`eea.runs.target_noise`), or None for none.
        changes: differences no unknown kind can say (``[[target.model]]``,
            `eea.robot.reality`): the target is then a robot of its own.
        events: changes scheduled after given trials (``[[target.events]]``,
            `eea.runs.events`): damage in the middle of a run.
    """

    name: str
    masses: np.ndarray | None
    lags: np.ndarray | None
    parameters: tuple[tuple[str, str, float], ...] = ()
    noise: NoiseSpec | None = None
    changes: tuple[Change, ...] = ()
    events: tuple[Event, ...] = ()

    def robot_of(self, robot: Robot) -> Robot:
        """The robot the target is: ``robot``, or its copy with the undeclared changes."""
        return reality(robot, self.changes, f"target {self.name!r}")

    def to_toml(self) -> str:
        """The spec as a target file."""
        table: dict[str, object] = {}
        if self.masses is not None:
            table["masses"] = [float(m) for m in self.masses]
        if self.lags is not None:
            table["lags"] = [int(x) for x in self.lags]
        text = dump_toml({"target": table}, {"target": f"hidden target: {self.name}"})
        for kind, name, value in self.parameters:
            v = int(value) if kind == "sensor_lag" else float(value)
            text += (
                f"[[target.parameters]]\nkind = {toml_value(kind)}\n"
                f"{ENTITY[kind]} = {toml_value(name)}\nvalue = {toml_value(v)}\n\n"
            )
        if self.noise is not None:
            text += self.noise.to_toml(ENTITY)
        return (
            text
            + "".join(c.table() for c in self.changes)
            + "".join(e.table() for e in self.events)
        )

    def simulator(self, robot: Robot, trial: int = 1) -> SimParams:
        """The hidden robot as a simulator (batch 1) of ``robot``, as trial ``trial`` finds it.

        Its table holds every field an event changes (before its trial, at the target's
        value), so that it is the same table at every trial.

        Raises:
            ConfigError: for a value that does not fit the robot (one line, naming it).
        """
        where = f"target {self.name!r}"
        wiring = robot.wiring
        values: dict[Field, float] = {}
        if self.masses is not None:
            if len(self.masses) != len(robot.mass_bodies):
                raise ConfigError(
                    f"{where} [target] masses must be a list of {len(robot.mass_bodies)} "
                    f"numbers (kg), one per body of {', '.join(robot.mass_bodies)}"
                )
            values.update(zip(robot.mass_fields, (float(m) for m in self.masses)))
        lags = np.zeros(wiring.n_sensors, dtype=np.int64)
        if self.lags is not None:
            if len(self.lags) != wiring.n_sensors:
                raise ConfigError(
                    f"{where} [target] lags must be a list of {wiring.n_sensors} whole "
                    f"numbers, one per sensor of {', '.join(wiring.sensor_names)}"
                )
            lags[:] = self.lags
        scheduled = [(e.kind, e.name, e.value, e.after) for e in self.events if e.kind != STUCK]
        steps = [(k, n, v, 0) for k, n, v in self.parameters] + scheduled
        for i, (kind, name, value, after) in enumerate(steps):
            at = f"{where} [[target.parameters]] {i + 1}"
            if after:  # an event: its field in the table from the start, its value after
                at = f"{where} [[target.events]] after trial {after}"
            if after and after >= trial:
                if kind != "sensor_lag":
                    field = Field(kind, name)
                    try:
                        default = float(default_values(robot.model, (field,))[0])
                    except ValueError as err:
                        raise ConfigError(f"{at}: {err}") from None
                    values.setdefault(field, default)
                elif name not in wiring.sensor_names:
                    raise ConfigError(f"{at}: sensor {name!r} is not read by the network")
                continue
            if kind == "sensor_lag":
                if name not in wiring.sensor_names:
                    raise ConfigError(f"{at}: sensor {name!r} is not read by the network")
                lags[wiring.sensor_names.index(name)] = int(value)
                continue
            field = Field(kind, name)
            try:
                default = float(default_values(robot.model, (field,))[0])
            except ValueError as err:
                raise ConfigError(f"{at}: {err}") from None
            values[field] = (values.get(field, default) + value) if kind == "body_mass" else value
        fields = tuple(values)
        return SimParams(np.array([list(values.values())]).reshape(1, -1), lags[None], fields)

    def truth(self, robot: Robot, space: EstimationSpace) -> np.ndarray:
        """The true value of each estimated parameter (p,), in the estimation's units.

        A mass parameter's truth is the target's mass minus the default; a parameter the
        target does not change has its default (0 added, no lag, gain factor 1, the
        model's friction, force limit or damping).
        """
        sim = self.simulator(robot)
        table = sim.fields or ()
        out = np.empty(space.n_genes)
        for k, p in enumerate(space.parameters):
            if p.integer:
                out[k] = sim.lags[0, space.sensors.index(p.name)]
                continue
            default = float(default_values(robot.model, (p.field,))[0])
            value = float(sim.values[0, table.index(p.field)]) if p.field in table else default
            out[k] = value - default if p.kind == "body_mass" else value
        return out


def check_in_prior(spec: TargetSpec, robot: Robot, space: EstimationSpace) -> None:
    """Refuse a target whose hidden value of an unknown lies outside that unknown's range.

    The estimation could never find it (its genes cover the range alone).

    Raises:
        ConfigError: one line naming the unknown, its hidden value and its range.
    """
    truth = spec.truth(robot, space)
    for p, value in zip(space.parameters, truth):
        if not p.low - 1e-12 <= value <= p.high + 1e-12:
            unit = " kg added" if p.kind == "body_mass" else ""
            raise ConfigError(
                f"target {spec.name!r}: the hidden {p.kind} of {p.name!r} is {value:g}{unit}, "
                f"outside its unknown's range [{p.low:g}, {p.high:g}] in "
                "[[estimation.parameters]]: widen the range, or change the target"
            )


def _number(where: str, value: object, low: float, high: float, integer: bool = False) -> float:
    if integer:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and math.isfinite(float(value))  # type: ignore[arg-type]
    if not ok or not low <= value <= high:  # type: ignore[operator]
        what = "a whole number" if integer else "a finite number"
        raise ConfigError(f"{where} must be {what} in [{low:g}, {high:g}], got {value!r}")
    return float(value)  # type: ignore[arg-type]


TARGET_BOUNDS: dict[str, tuple[float, float]] = {
    **{k: v for k, v in PARAMETER_BOUNDS.items() if k != "sensor_lag"},  # lags: [0, max_lag]
    "body_mass": (-MAX_MASS, MAX_MASS),  # kg added: negative too
    "geom_friction": (0, 1e7),  # a target's friction has always been allowed past 100
}
"""Where a target's value of each kind must lie (lags: [0, max_lag])."""


def _parameters(where: str, raw: object, max_lag: int) -> tuple[tuple[str, str, float], ...]:
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ConfigError(f"{where} [[target.parameters]] must be a list of tables")
    out = []
    for i, table in enumerate(raw):
        at = f"{where} [[target.parameters]] {i + 1}"
        kind, name = parse_head(at, table, "value")
        if "value" not in table:
            raise ConfigError(f"{at} is missing value")
        bounds = (0, max_lag) if kind == "sensor_lag" else TARGET_BOUNDS[kind]
        value = _number(f"{at} value", table["value"], *bounds, integer=kind == "sensor_lag")
        out.append((kind, name, value))
    return tuple(out)


def parse_target(raw: object, name: str, max_lag: int = 20) -> TargetSpec:
    """Validate a parsed target file.

    ``masses`` and ``lags`` (the paper's format) are both required unless
    ``[[target.parameters]]`` is given; with it either may be left out. Names and list
    lengths are checked against the robot when the target is made
    (`TargetSpec.simulator`).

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
        if key not in ("masses", "lags", "noise", "parameters", "model", "events"):
            raise ConfigError(
                f"{where} has an unknown key {key!r}; allowed: events, lags, masses, model, "
                "noise, parameters"
            )
    parameters = _parameters(where, table["parameters"], max_lag) if "parameters" in table else ()
    changes = parse_changes(where, table["model"]) if "model" in table else ()
    events = parse_events(where, table["events"], max_lag) if "events" in table else ()
    if "parameters" not in table and not changes:
        for key in ("masses", "lags"):
            if key not in table:
                raise ConfigError(f"{where} is missing [target] {key}")
    masses = lags = None
    if "masses" in table:
        masses = table["masses"]
        if not isinstance(masses, list) or not masses:
            raise ConfigError(f"{where} [target] masses must be a list of numbers (kg)")
        for i, m in enumerate(masses):
            ok = isinstance(m, (int, float)) and not isinstance(m, bool) and math.isfinite(m)
            if not ok or m <= 0 or m > MAX_MASS:
                raise ConfigError(
                    f"{where} [target] masses[{i}] must be a finite number in "
                    f"(0, {MAX_MASS:g}] kg, got {m!r}"
                )
        masses = np.array(masses, dtype=np.float64)
    if "lags" in table:
        lags = table["lags"]
        if not isinstance(lags, list) or not lags:
            raise ConfigError(f"{where} [target] lags must be a list of whole numbers")
        for i, lag in enumerate(lags):
            if isinstance(lag, bool) or not isinstance(lag, int) or not 0 <= lag <= max_lag:
                raise ConfigError(
                    f"{where} [target] lags[{i}] must be a whole number in [0, {max_lag}], "
                    f"got {lag!r}"
                )
        lags = np.array(lags, dtype=np.int64)
    noise = parse_noise(where, table["noise"], max_lag) if "noise" in table else None
    return TargetSpec(name, masses, lags, parameters, noise, changes, events)


def load_target(name_or_path: str, max_lag: int = 20) -> TargetSpec:
    """A built-in target by name (``paper``) or a target file by path.

    Raises:
        ConfigError: for an unknown name, an unreadable file or invalid contents.
    """
    if name_or_path in BUILTIN_TARGETS:
        text = resources.files("eea.runs").joinpath("builtin_targets", f"{name_or_path}.toml")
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
    candidate with the true values reproduces its recordings exactly. A target with noise
    (``spec.noise`` active) runs each trial through the NumPy engine with that trial's
    draw (`eea.runs.target_noise`); ``trials`` is the number of the last trial run, so
    setting it before a trial (a resumed run, a target program's request) picks its noise.

    Args:
        robot: the robot.
        spec: the hidden values.
        engine: the rollout engine.
    """

    def __init__(self, robot: Robot, spec: TargetSpec, engine: Engine) -> None:
        self.robot = spec.robot_of(robot)  # the target's own robot where it has changes
        self.spec = spec
        self.engine = engine
        self.trials = 0
        self._params = spec.simulator(self.robot)

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run one controller (weights,) for ``steps`` steps on the hidden robot."""
        controller = np.asarray(controller, dtype=np.float64).reshape(1, -1)
        index = self.trials + 1
        noise, params = self.spec.noise, self._params
        events = happened(self.spec.events, index)
        if events:
            params = self.spec.simulator(self.robot, index)
        robot = self.robot
        stuck = stuck_sensors(robot, events, f"target {self.spec.name!r}")
        if stuck:
            robot = robot.with_stuck(stuck)  # the same model, a sensor stuck
        if noise is not None and noise.active:
            params, start, perturb = draw_noise(noise, robot, params, index, steps)
            q0 = None if start is None else start[None]
            result = NumpyEngine(1).rollout(
                robot, params, controller, steps, start=q0, perturb=perturb
            )
        else:
            start, result = None, self.engine.rollout(robot, params, controller, steps)
        self.trials = index
        return Recording(
            controller[0].copy(),
            result.sensors[0],
            result.com[0],
            self.robot.forward,
            start,
            int(result.fell[0]),
        )
