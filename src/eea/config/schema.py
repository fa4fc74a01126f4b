"""Validation of a configuration: types, ranges, choices; to and from plain dicts.

Unknown sections or keys, wrong types and values out of range are refused with a
`ConfigError` whose one-line message names the field and what is allowed.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, fields
from typing import Any

from eea.config.retired import refuse_retired_key, retired_choice
from eea.config.sections import (
    AGGREGATES,
    CHANGE_CHECKS,
    DRIVES,
    EXPLORATION_STARTS,
    FIND_MISSING,
    GUIDES,
    HEDGES,
    METRICS,
    MISFIT_CHECKS,
    OPTIMIZERS,
    SOURCES,
    STARTS,
    BaselineSettings,
    ControllerSettings,
    EstimationSettings,
    ExplorationSettings,
    RunSettings,
    TrialSettings,
)
from eea.errors import ConfigError
from eea.robot.parameters import ENTITY, MAX_MASS, Parameter, parse_parameters
from eea.robot.spec import QUADRUPED_ONLY, RobotSpec
from eea.robot.wiring import FORWARDS
from eea.rollout import ENGINES
from eea.search.ga import GASettings, brood_sizes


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

_BIG = 10**9
_CHOICES: dict[str, dict[str, tuple[str, ...]]] = {
    "run": {"engine": ENGINES},
    "exploration": {
        "ensemble_source": SOURCES,
        "aggregate": AGGREGATES,
        "hedge": HEDGES,
        "start": EXPLORATION_STARTS,
    },
    "estimation": {
        "optimizer": OPTIMIZERS,
        "drive": DRIVES,
        "metric": METRICS,
        "start": STARTS,
        "guide": GUIDES,
        "misfit_check": MISFIT_CHECKS,
        "find_missing": FIND_MISSING,
    },
    "robot": {"forward": FORWARDS},
    "trial": {"change_check": CHANGE_CHECKS},
}
_FREE_STRINGS = {
    ("robot", key)
    for key in ("mjcf", "start", "root", "orientation", "angular_velocity", "servo_range")
}
# Allowed closed ranges [low, high]; an open end is marked by a strict flag.
_RANGES: dict[str, dict[str, tuple[float, float, bool]]] = {
    # name: (low, high, low_is_strict)
    "run": {
        "passes": (1, 9_999, False),  # baselines draw from pass indices 10,000 and up
        "seed": (0, 2**63 - 1, False),
        "threads": (0, 4096, False),
        "transfer_tolerance": (0, 1, False),
        "stall_passes": (0, 100_000, False),
        "misfit_stop": (0, 100_000, False),
    },
    "exploration": {
        "population": (2, 1_000_000, False),
        "generations": (1, 1_000_000, False),
        "steps": (1, 10_000_000, False),
        "ensemble": (1, 10_000, False),
        "ensemble_mass_sd": (0, 1000, False),
        "ensemble_lag_jitter": (0, 100_000, False),
        "ensemble_spread_floor": (0, 1, False),
        "trust_misfit": (0, 1, False),
        "cvar_fraction": (0, 1, True),
    },
    "estimation": {
        "population": (2, 1_000_000, False),
        "generations": (1, 1_000_000, False),
        "header": (1, 10_000_000, False),
        "window": (1, 10_000_000, False),
        "max_mass_increase": (0, 1000, True),
        "max_lag": (0, 100_000, False),
        "uncertainty_tolerance": (0, 1, False),
        "trial_levels": (2, 1001, False),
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
        "timestep": (0, 0.1, False),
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
        "fall_height": (0, 1, False),
        "max_tilt": (0, 180, False),
        "servo_kp": (0, 1e7, False),
        "servo_kv": (0, 1e7, False),
        "servo_span": (0, 100, True),
        "input_scale": (0, 1e6, True),
    },
    "controller": {"hidden": (1, 1000, False)},
    "trial": {"timeout_s": (0, 1e6, True), "retries": (0, 1000, False), "retests": (0, 100, False)},
    "baselines": {
        "no_estimation_trials": (1, 100_000, False),
        "target_generations": (1, 1_000_000, False),
        "noise_simulators": (1, 10_000, False),
        "best_of": (1, 1000, False),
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
            refuse_retired_key(name, key)
            raise ConfigError(
                f"config [{name}] has an unknown key {key!r}; allowed: {', '.join(sorted(known))}"
            )
    values = {}
    for key, value in raw.items():
        where = f"config [{name}] {key}"
        kind = hints[key]
        if (name, key) == ("estimation", "parameters"):
            values[key] = parse_parameters(where, value)
        elif (name, key) == ("estimation", "trial_parameters"):
            values[key] = parse_parameters(where, value, "estimation.trial_parameters")
        elif kind == tuple[tuple[str, float], ...]:  # a table of names to factors
            if not isinstance(value, dict) or not all(isinstance(k, str) and k for k in value):
                raise ConfigError(f"{where} must be a table of sensor names to numbers")
            values[key] = tuple(
                (k, _check_number(f"{where}.{k}", v, float, _RANGES[name][key]))
                for k, v in value.items()
            )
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
                raise ConfigError(
                    f"{where} must be one of {', '.join(choices)}, got {value!r}"
                    + retired_choice(name, key, value)
                )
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
    if config.robot.mjcf:
        for key in QUADRUPED_ONLY:
            if getattr(config.robot, key) != getattr(RobotSpec(), key):
                raise ConfigError(
                    f"config [robot] {key} describes the built-in quadruped; with [robot] mjcf "
                    "the file's own values apply: remove it (or change the file)"
                )
    if config.run.misfit_stop and est.misfit_check == "off":
        raise ConfigError(
            'config [run] misfit_stop needs [estimation] misfit_check = "restarts" (an '
            "unchecked misfit may be a failed search), or misfit_stop = 0"
        )
    if est.find_missing != "off" and est.misfit_check == "off":
        raise ConfigError(
            'config [estimation] find_missing needs misfit_check = "restarts" (what is '
            'missing is looked for where a misfit is confirmed), or find_missing = "off"'
        )
    if exp.hedge != "off" and est.misfit_check == "off":
        raise ConfigError(
            'config [exploration] hedge needs [estimation] misfit_check = "restarts" (the '
            'hedge acts where a misfit is confirmed), or hedge = "off"'
        )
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


def _plain(key: str, value: Any) -> Any:
    if key == "input_scale":
        return dict(value)
    if key in ("parameters", "trial_parameters"):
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
