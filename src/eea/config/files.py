"""Configuration files: read (paths made absolute), laid over others, and written.

``eea config`` prints the complete default configuration (`config_toml`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from eea.config.schema import Config, from_dict, to_dict
from eea.config.toml_io import dump_toml, read_toml
from eea.errors import ConfigError
from eea.robot.spec import QUADRUPED_ONLY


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


_COMMENTS = {
    "run": "passes, seed, physics threads (0: every core), optional early stops (0: off)",
    "exploration": "controller search: GA population and generations, steps per trial, "
    "robust ensemble (1: off)",
    "estimation": "simulator search: GA, rolling-mean header and window, gene ranges",
    "ga": "operators of both GAs; fractions, so that any population size works",
    "robot": "the quadruped: sizes (m), masses (kg), servo gains, physics timestep (s; 0: "
    "its own); or an MJCF file (mjcf) with its sensors, actuators, start, forward and scales; "
    "the health rule (fall_height, max_tilt)",
    "controller": "the network: recurrent hidden neurons (inputs and outputs: the robot's)",
    "trial": "target trials: a program's seconds per trial and retries after a failure; "
    "retests of a controller that may be the champion",
    "baselines": "eea replicate's baselines: no estimation, evolution on the target, noise",
}


def config_toml(config: Config) -> str:
    """The configuration as a complete TOML document (what ``eea config`` prints).

    For a robot from an MJCF file the quadruped's own fields are left out: they describe
    no part of it (and a file cannot set them, `eea.config.schema`).
    """
    tables = to_dict(config)
    if config.robot.mjcf:
        tables["robot"] = {k: v for k, v in tables["robot"].items() if k not in QUADRUPED_ONLY}
    return dump_toml(tables, _COMMENTS)


def recorded_with(path: str | Path, section: str, **values: Any) -> str:
    """A recorded configuration file's text with some fields of one section changed.

    Everything else stays as the file has it, byte for byte (a run's config.toml is written
    by `config_toml`, which this reads back exactly): the fields a file of an older eea
    lacks stay absent, so they keep the defaults of the eea that wrote it.

    Raises:
        ConfigError: if the file cannot be read or the section is not a table.
    """
    raw = read_toml(path, "config")
    table = raw.setdefault(section, {})
    if not isinstance(table, dict):
        raise ConfigError(f"config [{section}] must be a table, got {table!r}")
    table.update(values)
    return dump_toml(raw, _COMMENTS)
