"""The run configuration: one TOML file, seven sections, every default from SPEC.

``eea config`` prints the complete default configuration. Unknown sections or keys,
wrong types and values out of range are refused with a `ConfigError` whose one-line
message names the field and what is allowed.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from eea.ensemble import AGGREGATES, SOURCES
from eea.errors import ConfigError
from eea.ga import GASettings, brood_sizes
from eea.parameters import ENTITY, MAX_MASS, Parameter, parse_parameters
from eea.robot import RobotSpec
from eea.rollout import ENGINES
from eea.toml_io import dump_toml, read_toml
from eea.trial_choice import RULES as TRIAL_RULES
from eea.wiring import FORWARDS


@dataclass(frozen=True)
class RunSettings:
    """The ``[run]`` section.

    Attributes:
        passes: estimation-exploration cycles (each costs one target trial).
        seed: the run's only seed.
        threads: physics threads (0: every core). Results do not depend on it.
        transfer_tolerance: stop early once |target - sim| <= tolerance * |sim| for the
            pass's controller (0: never).
        stall_passes: stop early once the estimation fitness has not improved for this
            many passes (0: never).
        engine: rollout engine: ``auto`` (compiled where available), ``c`` or ``numpy``.
            Results agree to rounding (1e-9 over 50 steps), not bit for bit, because the
            engines' tanh differ in the last bit.
    """

    passes: int = 20
    seed: int = 0
    threads: int = 0
    transfer_tolerance: float = 0.0
    stall_passes: int = 0
    engine: str = "auto"


@dataclass(frozen=True)
class ExplorationSettings:
    """The ``[exploration]`` section: the controller search.

    Attributes:
        population: genomes per generation.
        generations: generations per pass (the initial population is the first).
        steps: control steps of an evaluation (and of a target trial).
        ensemble: K, simulators each controller is scored in (1: the paper; see
            `eea.ensemble`).
        ensemble_source: where the members come from: ``noise``, ``estimation``, ``both``.
        ensemble_mass_sd: SD of the Gaussian noise on every body's mass (kg).
        ensemble_lag_jitter: largest jitter of every lag (steps, uniform in -j..j).
        aggregate: how K distances become one fitness: ``mean``, ``mean_minus_std``,
            ``cvar``.
        aggregate_weight: w in mean - w * SD.
        cvar_fraction: share of the worst members that ``cvar`` averages.
        trial_choice: which controller of the final population is tried on the target:
            ``best`` (the paper), ``disagreement`` or ``best_informative``
            (`eea.trial_choice`).
        disagreement_models: K, the best distinct estimation models whose predictions of
            the first ``header`` steps are compared.
    """

    population: int = 100
    generations: int = 30
    steps: int = 1000
    ensemble: int = 1
    ensemble_source: str = "noise"
    ensemble_mass_sd: float = 0.0
    ensemble_lag_jitter: int = 0
    aggregate: str = "mean"
    aggregate_weight: float = 1.0
    cvar_fraction: float = 0.5
    trial_choice: str = "best"
    disagreement_models: int = 5


@dataclass(frozen=True)
class EstimationSettings:
    """The ``[estimation]`` section: the simulator search.

    Attributes:
        population: genomes per generation.
        generations: generations per pass.
        header: initial steps of each series compared by the rolling mean metric.
        window: width of the rolling window (odd).
        max_mass_increase: largest mass increase a gene encodes (kg).
        max_lag: largest sensor lag a gene encodes (steps).
        optimizer: the search: ``ga`` (the paper), ``ga_carry`` (the paper's GA from the
            previous pass's whole final population), ``cmaes`` (CMA-ES from the previous
            estimate) or ``alternating`` (sweeps of every lag between CMA-ES runs on the
            continuous parameters, `eea.alternating`); the same evaluation budget each
            (SPEC §7).
        uncertainty_tolerance: how far below the best fitness a parameter value still
            counts as consistent with the recordings, for each parameter's spread
            (`eea.uncertainty`).
        parameters: the unknowns (``[[estimation.parameters]]``, `eea.parameters`), in
            gene order; empty: every mass body's mass increase in [0, max_mass_increase]
            and every sensor's lag in [0, max_lag] (the paper's 17 for the quadruped).
    """

    population: int = 100
    generations: int = 30
    header: int = 20
    window: int = 5
    max_mass_increase: float = 3.0
    max_lag: int = 20
    optimizer: str = "ga"
    uncertainty_tolerance: float = 1e-4
    parameters: tuple[Parameter, ...] = ()


@dataclass(frozen=True)
class ControllerSettings:
    """The ``[controller]`` section: the network's size.

    Its inputs and outputs come from the robot's sensors and actuators.

    Attributes:
        hidden: recurrent hidden neurons (the paper: 3).
    """

    hidden: int = 3


@dataclass(frozen=True)
class TrialSettings:
    """The ``[trial]`` section: how a target program (``--target-cmd``) is run.

    Attributes:
        timeout_s: seconds one target trial may take.
        retries: further attempts after a failed trial (0: the run stops at the first).
    """

    timeout_s: float = 600.0
    retries: int = 0


@dataclass(frozen=True)
class BaselineSettings:
    """The ``[baselines]`` section (used by ``eea replicate``).

    Attributes:
        no_estimation_trials: controllers evolved in the default simulator and transferred.
        target_generations: generation budget of evolution on the target (population as in
            exploration; the initial population is the first generation).
        noise_simulators: K, the prior simulators each noise-injection evaluation averages.
    """

    no_estimation_trials: int = 5
    target_generations: int = 90
    noise_simulators: int = 4


@dataclass(frozen=True)
class Config:
    """A complete, validated configuration."""

    run: RunSettings = field(default_factory=RunSettings)
    exploration: ExplorationSettings = field(default_factory=ExplorationSettings)
    estimation: EstimationSettings = field(default_factory=EstimationSettings)
    ga: GASettings = field(default_factory=GASettings)
    robot: RobotSpec = field(default_factory=RobotSpec)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    trial: TrialSettings = field(default_factory=TrialSettings)
    baselines: BaselineSettings = field(default_factory=BaselineSettings)

    def replace(self, section: str, **values: Any) -> Config:
        """A validated copy with some fields of one section changed."""
        raw = to_dict(self)
        raw[section].update(values)
        return from_dict(raw)


_SECTIONS: dict[str, type] = {
    "run": RunSettings,
    "exploration": ExplorationSettings,
    "estimation": EstimationSettings,
    "ga": GASettings,
    "robot": RobotSpec,
    "controller": ControllerSettings,
    "trial": TrialSettings,
    "baselines": BaselineSettings,
}

OPTIMIZERS = ("ga", "ga_carry", "cmaes", "alternating")
_BIG = 10**9
_CHOICES: dict[str, dict[str, tuple[str, ...]]] = {
    "run": {"engine": ENGINES},
    "exploration": {
        "ensemble_source": SOURCES,
        "aggregate": AGGREGATES,
        "trial_choice": TRIAL_RULES,
    },
    "estimation": {"optimizer": OPTIMIZERS},
    "robot": {"forward": FORWARDS},
}
_FREE_STRINGS = {("robot", "mjcf"), ("robot", "start"), ("robot", "root")}
# Allowed closed ranges [low, high]; an open end is marked by a strict flag.
_RANGES: dict[str, dict[str, tuple[float, float, bool]]] = {
    # name: (low, high, low_is_strict)
    "run": {
        "passes": (1, 9_999, False),  # baselines draw from pass indices 10,000 and up
        "seed": (0, 2**63 - 1, False),
        "threads": (0, 4096, False),
        "transfer_tolerance": (0, 1, False),
        "stall_passes": (0, 100_000, False),
    },
    "exploration": {
        "population": (2, 1_000_000, False),
        "generations": (1, 1_000_000, False),
        "steps": (1, 10_000_000, False),
        "ensemble": (1, 10_000, False),
        "ensemble_mass_sd": (0, 1000, False),
        "ensemble_lag_jitter": (0, 100_000, False),
        "aggregate_weight": (0, 1000, False),
        "cvar_fraction": (0, 1, True),
        "disagreement_models": (2, 10_000, False),
    },
    "estimation": {
        "population": (2, 1_000_000, False),
        "generations": (1, 1_000_000, False),
        "header": (1, 10_000_000, False),
        "window": (1, 10_000_000, False),
        "max_mass_increase": (0, 1000, True),
        "max_lag": (0, 100_000, False),
        "uncertainty_tolerance": (0, 1, False),
    },
    "ga": {
        "survivor_fraction": (0, 1, True),
        "tournament": (1, _BIG, False),
        "mutation_rate": (0, 1, False),
        "nudge": (0, 2, False),
        "nudge_probability": (0, 1, False),
        "crossover_fraction": (0, 1, False),
    },
    "robot": {
        "timestep": (0, 0.1, True),
        "substeps": (1, 1000, False),
        "torso_half_size": (0, 10, True),
        "upper_length": (0, 10, True),
        "lower_length": (0, 10, True),
        "leg_radius": (0, 1, True),
        "torso_mass": (0, MAX_MASS, True),
        "leg_mass": (0, MAX_MASS, True),
        "kp": (0, 1e7, False),
        "kv": (0, 1e7, False),
        "max_torque": (0, 1e7, True),
        "friction": (0, 100, False),
        "jointvel_scale": (0, 1e6, False),
        "framepos_scale": (0, 1e6, False),
        "accelerometer_scale": (0, 1e6, False),
        "gyro_scale": (0, 1e6, False),
    },
    "controller": {"hidden": (1, 1000, False)},
    "trial": {"timeout_s": (0, 1e6, True), "retries": (0, 1000, False)},
    "baselines": {
        "no_estimation_trials": (1, 100_000, False),
        "target_generations": (1, 1_000_000, False),
        "noise_simulators": (1, 10_000, False),
    },
}


def _describe_range(low: float, high: float, strict: bool) -> str:
    def num(x: float) -> str:
        return str(x) if isinstance(x, int) else f"{x:g}"

    return f"{'(' if strict else '['}{num(low)}, {num(high)}]"


def _check_number(where: str, value: Any, kind: type, rng: tuple[float, float, bool]) -> Any:
    low, high, strict = rng
    allowed = _describe_range(low, high, strict)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be a whole number in {allowed}, got {value!r}")
    else:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number in {allowed}, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where} must be a finite number in {allowed}, got {value!r}")
    if value < low or value > high or (strict and value == low):
        raise ConfigError(f"{where} must be in {allowed}, got {value!r}")
    return value


def _section(name: str, raw: Any) -> Any:
    cls = _SECTIONS[name]
    if not isinstance(raw, dict):
        raise ConfigError(f"config [{name}] must be a table, got {raw!r}")
    hints = typing.get_type_hints(cls)
    known = {f.name for f in fields(cls)}
    for key in raw:
        if key not in known:
            raise ConfigError(
                f"config [{name}] has an unknown key {key!r}; allowed: {', '.join(sorted(known))}"
            )
    values = {}
    for key, value in raw.items():
        where = f"config [{name}] {key}"
        kind = hints[key]
        if (name, key) == ("estimation", "parameters"):
            values[key] = parse_parameters(where, value)
        elif kind == tuple[str, ...]:
            if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
                raise ConfigError(f"{where} must be a list of names, got {value!r}")
            if len(set(value)) != len(value):
                raise ConfigError(f"{where} names an entry twice")
            values[key] = tuple(value)
        elif kind is str and (name, key) in _FREE_STRINGS:
            if not isinstance(value, str):
                raise ConfigError(f"{where} must be a string, got {value!r}")
            values[key] = value
        elif typing.get_origin(kind) is tuple:
            n = len(typing.get_args(kind))
            if not isinstance(value, (list, tuple)) or len(value) != n:
                raise ConfigError(f"{where} must be a list of {n} numbers, got {value!r}")
            values[key] = tuple(
                _check_number(f"{where}[{i}]", v, float, _RANGES[name][key])
                for i, v in enumerate(value)
            )
        elif kind is str:
            choices = _CHOICES[name][key]
            if not isinstance(value, str) or value not in choices:
                raise ConfigError(f"{where} must be one of {', '.join(choices)}, got {value!r}")
            values[key] = value
        else:
            values[key] = _check_number(where, value, kind, _RANGES[name][key])
    return cls(**values)


def from_dict(raw: dict[str, Any]) -> Config:
    """Validate a configuration given as nested dicts (as TOML parses it).

    Missing sections and keys take their defaults.

    Raises:
        ConfigError: on an unknown section or key, a wrong type or a value out of range.
    """
    if not isinstance(raw, dict):
        raise ConfigError("config must be a table of sections")
    for key in raw:
        if key not in _SECTIONS:
            raise ConfigError(
                f"config has an unknown section [{key}]; allowed: {', '.join(_SECTIONS)}"
            )
    config = Config(**{name: _section(name, raw.get(name, {})) for name in _SECTIONS})
    _check_consistency(config)
    return config


def _check_consistency(config: Config) -> None:
    est, exp = config.estimation, config.exploration
    if est.window % 2 == 0:
        raise ConfigError(f"config [estimation] window must be odd, got {est.window}")
    if est.window > est.header:
        raise ConfigError(
            f"config [estimation] window must be at most header ({est.header}), got {est.window}"
        )
    if est.header > exp.steps:
        raise ConfigError(
            f"config [estimation] header must be at most [exploration] steps ({exp.steps}), "
            f"got {est.header}"
        )
    for name, section in (("exploration", exp), ("estimation", est)):
        try:
            brood_sizes(config.ga, section.population)
        except ValueError as err:
            raise ConfigError(f"config [{name}] population: {err}") from None


def load_config(path: str | Path | None = None) -> Config:
    """Read and validate a TOML configuration file (``None``: the defaults).

    Raises:
        ConfigError: if the file cannot be read or parsed, or is invalid.
    """
    if path is None:
        return Config()
    return from_dict(resolve_paths(read_toml(path, "config"), Path(path).parent))


def resolve_paths(raw: dict[str, Any], base: Path) -> dict[str, Any]:
    """``[robot] mjcf`` made absolute against the directory of the file it was read from.

    A run's recorded configuration then names the same file wherever it is read.
    """
    robot = raw.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("mjcf"), str) and robot["mjcf"]:
        mjcf = Path(robot["mjcf"]).expanduser()
        if not mjcf.is_absolute():
            raw = {**raw, "robot": {**robot, "mjcf": str((base / mjcf).resolve())}}
    return raw


def overlay_file(raw: dict[str, dict[str, Any]], path: str | Path) -> dict[str, dict[str, Any]]:
    """A configuration file's sections laid over raw sections (a copy; keys replaced).

    Raises:
        ConfigError: if the file cannot be read or a section is not a table.
    """
    merged = {k: dict(v) for k, v in raw.items()}
    for section, values in resolve_paths(read_toml(path, "config"), Path(path).parent).items():
        if not isinstance(values, dict):
            raise ConfigError(f"config [{section}] must be a table, got {values!r}")
        merged.setdefault(section, {}).update(values)
    return merged


def _plain(key: str, value: Any) -> Any:
    if key == "parameters":
        return [{"kind": p.kind, ENTITY[p.kind]: p.name, "range": _range(p)} for p in value]
    return list(value) if isinstance(value, tuple) else value


def _range(p: Parameter) -> list[float | int]:
    if p.integer:
        return [int(p.low), int(p.high)]
    return [p.low, p.high]


def to_dict(config: Config) -> dict[str, dict[str, Any]]:
    """The configuration as nested dicts of plain values."""
    out = {}
    for name in _SECTIONS:
        section = getattr(config, name)
        out[name] = {f.name: _plain(f.name, getattr(section, f.name)) for f in fields(section)}
    return out


_COMMENTS = {
    "run": "passes, seed, physics threads (0: every core), optional early stops (0: off)",
    "exploration": "controller search: GA population and generations, steps per trial, "
    "robust ensemble (1: off)",
    "estimation": "simulator search: GA, rolling-mean header and window, gene ranges",
    "ga": "operators of both GAs; fractions, so that any population size works",
    "robot": "the quadruped: sizes (m), masses (kg), servo gains, physics timestep (s); "
    "or an MJCF file (mjcf) with its sensors, actuators, start, forward and scales",
    "controller": "the network: recurrent hidden neurons (inputs and outputs: the robot's)",
    "trial": "a target program (--target-cmd): seconds per trial, retries after a failure",
    "baselines": "eea replicate's baselines: no estimation, evolution on the target, noise",
}


def config_toml(config: Config) -> str:
    """The configuration as a complete TOML document (what ``eea config`` prints)."""
    return dump_toml(to_dict(config), _COMMENTS)
