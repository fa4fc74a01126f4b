"""TOML in and out: one-line errors on reading, a small writer of plain values.

Reading is the standard library's `tomllib`. Writing stays this small writer rather than
``tomli-w``: the files eea writes carry a comment per section (``eea config`` prints
them, and the run's config.toml keeps them), which ``tomli-w`` cannot write, and they hold
only numbers, strings, lists and arrays of tables, which are a few lines here; every file
is read back by `tomllib` in the tests.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from eea.errors import ConfigError


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Parse a TOML file, turning every failure into a one-line `ConfigError`."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as err:
        raise ConfigError(f"cannot read {what} file {str(path)!r}: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{what} file {str(path)!r} is not valid TOML: {err}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} file {str(path)!r} is not valid TOML: not UTF-8") from None


def toml_value(value: Any) -> str:
    """One value in TOML syntax (numbers, booleans, strings, lists and inline tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML cannot hold {value!r}")
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):  # an inline table
        return (
            "{"
            + ", ".join(f"{toml_value(str(k))} = {toml_value(v)}" for k, v in value.items())
            + "}"
        )
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def dump_toml(tables: dict[str, dict[str, Any]], comments: dict[str, str] | None = None) -> str:
    """Tables of plain values as a TOML document, with an optional comment per table."""
    out = []
    for name, table in tables.items():
        if comments and name in comments:
            out.append(f"# {comments[name]}")
        out.append(f"[{name}]")
        arrays = {}
        for k, v in table.items():
            if isinstance(v, list) and v and all(isinstance(t, dict) for t in v):
                arrays[k] = v  # an array of tables, written after the plain keys
            elif isinstance(v, list) and not v and k in ("parameters", "trial_parameters"):
                continue  # no declared tables: the defaults
            else:
                out.append(f"{k} = {toml_value(v)}")
        out.append("")
        for k, tables_ in arrays.items():
            for t in tables_:
                out.append(f"[[{name}.{k}]]")
                out.extend(f"{kk} = {toml_value(vv)}" for kk, vv in t.items())
                out.append("")
    return "\n".join(out)
