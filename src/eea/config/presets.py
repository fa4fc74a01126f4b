"""Named configurations, and the defaults a configuration written by an older eea assumed.

``--preset paper`` (``eea run``, ``eea replicate``, ``eea config``) is the paper's
algorithm exactly as published (docs/results/paper): every field whose eea default has
since moved away from the paper is set back. A configuration file is laid over the
preset, and the command line over both.

A run's recorded config.toml names every field that existed when it was written; a field
added later takes the default it had before it existed (`LEGACY`): a run or replication
made by eea 0.2 resumes, and is reported, with the paper's GA it ran with, whatever the
default is now. A retired field is read as today's setting where it changed nothing, and
refused otherwise (`eea.config.retired`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from eea.config.files import overlay_file, resolve_paths
from eea.config.retired import upgrade_recorded
from eea.config.schema import Config, from_dict
from eea.config.toml_io import read_toml
from eea.errors import ConfigError

PAPER: dict[str, dict[str, Any]] = {
    "exploration": {
        "ensemble": 1,
        "ensemble_source": "noise",
        "trust_misfit": 0.0,
        "start": "random",
    },
    "estimation": {
        "optimizer": "ga",
        "start": "keyframe",
        "drive": "closed_loop",
        "guide": "fitness",
    },
    "robot": {"fall_height": 0.0, "max_tilt": 180.0},
}
"""The paper's algorithm: the fields whose eea defaults differ from it, set back (the paper
counts every walk, a fall too: the health rule off)."""

PRESETS: dict[str, dict[str, dict[str, Any]]] = {"paper": PAPER}
"""Configuration presets of ``eea run`` and ``eea config`` (``eea replicate`` has more)."""

LEGACY: tuple[tuple[tuple[int, ...], dict[str, dict[str, Any]]], ...] = (
    ((0, 6, 0), {"estimation": {"optimizer": "ga"}}),
    (
        (0, 7, 0),
        {
            "exploration": {"ensemble": 1, "ensemble_source": "noise"},
            "estimation": {"start": "keyframe"},
        },
    ),
    ((0, 8, 0), {"estimation": {"drive": "closed_loop", "guide": "fitness"}}),
    ((0, 20, 0), {"robot": {"fall_height": 0.0, "max_tilt": 180.0}}),
)
"""(first version with a new default, the default a file from before it assumed). The
trust rule's defaults (off before eea 0.14, then the last trial's walk, the fit from
0.18) are read with its retired keys (`eea.config.retired`)."""


def _version(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(p) for p in str(text).split(".")[:3])
    except ValueError:
        return (0,)


def legacy_defaults(version: str | None) -> dict[str, dict[str, Any]]:
    """The defaults a configuration written by eea ``version`` assumed where they changed."""
    out: dict[str, dict[str, Any]] = {}
    if version is None:
        return out
    for since, values in LEGACY:
        if _version(version) < since:
            for section, fields in values.items():
                out.setdefault(section, {}).update(fields)
    return out


def with_legacy(
    raw: dict[str, Any], version: str | None, where: str = "this recording"
) -> dict[str, Any]:
    """Recorded sections as today's: fields they lack from `legacy_defaults`, retired read.

    Args:
        raw: the sections as recorded (not changed).
        version: the eea that recorded them (None: today's).
        where: what recorded them, for a refusal's message.

    Raises:
        RetiredError: where they ask for a retired setting (`eea.config.retired`).
    """
    merged = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
    for section, fields in legacy_defaults(version).items():
        table = merged.setdefault(section, {})
        if isinstance(table, dict):
            for key, value in fields.items():
                table.setdefault(key, value)
    robot = merged.get("robot")
    if version is not None and _version(version) < (0, 20, 0) and isinstance(robot, dict):
        if robot.get("mjcf"):  # [robot] timestep applied to the quadruped alone before 0.20
            robot["timestep"] = 0.0
    return upgrade_recorded(raw, merged, version, where)


def load_recorded(path: str | Path, version: str | None) -> Config:
    """A run's recorded configuration file, read with the defaults of the eea that wrote it.

    Raises:
        ConfigError: if it cannot be read, or asks for a retired setting (`RetiredError`).
    """
    raw = resolve_paths(read_toml(path, "config"), Path(path).parent)
    return from_dict(with_legacy(raw, version, f"run {str(Path(path).parent)!r}"))


def preset_config(preset: str | None, path: str | Path | None = None) -> Config:
    """A preset (None: the defaults) with a configuration file laid over it.

    Raises:
        ConfigError: for an unknown preset, or a file that cannot be used.
    """
    if preset is not None and preset not in PRESETS:
        raise ConfigError(f"--preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    raw: dict[str, dict[str, Any]] = {k: dict(v) for k, v in PRESETS.get(preset or "", {}).items()}
    return from_dict(raw if path is None else overlay_file(raw, path))
