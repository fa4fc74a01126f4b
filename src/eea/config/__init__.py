"""Layer 4, the configuration: one TOML file resolved into frozen settings.

`load_config` reads and validates a file (``eea config`` prints the defaults); every
section is a frozen dataclass (`eea.config.sections`), validated as a whole in
`eea.config.schema`; `eea.config.files` reads, overlays and writes files.

May import: `eea.errors`, `eea.robot`, `eea.rollout`, `eea.search`. Nothing here runs a
simulation.
"""

from __future__ import annotations

from eea.config.files import (
    config_toml,
    load_config,
    overlay_file,
    recorded_with,
    resolve_paths,
)
from eea.config.presets import (
    PAPER,
    PRESETS,
    legacy_defaults,
    load_recorded,
    preset_config,
    with_legacy,
)
from eea.config.retired import RetiredError
from eea.config.schema import Config, from_dict, to_dict
from eea.config.sections import (
    AGGREGATES,
    OPTIMIZERS,
    SOURCES,
    BaselineSettings,
    ControllerSettings,
    EstimationSettings,
    ExplorationSettings,
    RunSettings,
    TrialSettings,
)

__all__ = [
    "AGGREGATES",
    "PAPER",
    "PRESETS",
    "RetiredError",
    "legacy_defaults",
    "load_recorded",
    "recorded_with",
    "preset_config",
    "with_legacy",
    "OPTIMIZERS",
    "SOURCES",
    "BaselineSettings",
    "Config",
    "ControllerSettings",
    "EstimationSettings",
    "ExplorationSettings",
    "RunSettings",
    "TrialSettings",
    "config_toml",
    "from_dict",
    "load_config",
    "overlay_file",
    "resolve_paths",
    "to_dict",
]
