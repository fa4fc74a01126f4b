"""The configuration reference, generated from the schema that validates a configuration.

One row per key: its section, type, the values `eea.config.schema` accepts, its default
and its meaning (the ``Attributes:`` entry of its section's docstring). The documentation
site's configuration page is `reference_markdown`; a test checks that the rows are the
schema's keys, each with a meaning.
"""

from __future__ import annotations

import inspect
import re
import typing
from dataclasses import MISSING, dataclass, fields
from typing import Any

from eea.config.presets import PAPER
from eea.config.retired import RETIRED, RETIRED_IN
from eea.config.schema import _CHOICES, _FREE_STRINGS, _RANGES, _SECTIONS, _describe_range
from eea.robot.parameters import ENTITY, KINDS


@dataclass(frozen=True)
class Row:
    """One key of the configuration.

    Attributes:
        section: its ``[section]``.
        key: its name.
        kind: what it holds, in words (``whole number``, ``number``, ``name``, ...).
        allowed: the values the schema accepts, in words.
        default: the default, as TOML writes it.
        meaning: what it does (its section docstring's entry, one paragraph).
        paper: the value ``--preset paper`` sets, or "" where it keeps the default.
    """

    section: str
    key: str
    kind: str
    allowed: str
    default: str
    meaning: str
    paper: str = ""


def attribute_docs(cls: type) -> dict[str, str]:
    """The ``Attributes:`` entries of a class's Google-style docstring, one line each.

    Returns:
        name -> its description, its continuation lines joined with spaces.
    """
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    inside, name = False, None
    for line in doc.splitlines():
        if line.strip() == "Attributes:":
            inside = True
            continue
        if not inside:
            continue
        if line and not line.startswith(" "):  # the next section, or the end
            break
        entry = re.match(r"^    (\w+): (.*)$", line)
        if entry:
            name = entry.group(1)
            out[name] = entry.group(2).strip()
        elif name is not None and line.strip():
            out[name] += " " + line.strip()
    return out


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _kind_and_allowed(section: str, key: str, hint: Any) -> tuple[str, str]:
    if key in ("parameters", "trial_parameters"):
        kinds = ", ".join(f"`{k}` ({ENTITY[k]} = NAME)" for k in KINDS)
        extra = " (not `sensor_lag`)" if key == "trial_parameters" else ""
        return "array of tables", f"each: `kind` one of {kinds}{extra}; `range` = [low, high]"
    if hint == tuple[str, ...]:
        return "list of names", "distinct names the robot's model has"
    if hint is str and (section, key) in _FREE_STRINGS:
        return "string", {"mjcf": "a path to an MJCF file", "start": "`settle` or a keyframe"}.get(
            key, "a body of the model, or empty"
        )
    if hint is str:
        return "name", ", ".join(f"`{c}`" for c in _CHOICES[section][key])
    low, high, strict = _RANGES[section][key]
    allowed = _describe_range(low, high, strict)
    if typing.get_origin(hint) is tuple:
        n = len(typing.get_args(hint))
        return f"list of {n} numbers", f"each in {allowed}"
    if hint is int:
        return "whole number", allowed.replace(str(2**63 - 1), "2^63 - 1")
    return "number", allowed


def reference_rows() -> list[Row]:
    """Every key of every section, in the order `eea config` prints them."""
    rows = []
    for section, cls in _SECTIONS.items():
        hints = typing.get_type_hints(cls)
        docs = attribute_docs(cls)
        for f in fields(cls):
            default = f.default if f.default is not MISSING else f.default_factory()  # type: ignore[misc]
            kind, allowed = _kind_and_allowed(section, f.name, hints[f.name])
            shown = "none" if f.name in ("parameters", "trial_parameters") else _toml(default)
            paper = PAPER.get(section, {}).get(f.name)
            rows.append(
                Row(
                    section,
                    f.name,
                    kind,
                    allowed,
                    shown,
                    docs.get(f.name, ""),
                    "" if paper is None else _toml(paper),
                )
            )
    return rows


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def reference_markdown() -> str:
    """The configuration reference as Markdown: a table per section, then the retired keys."""
    out: list[str] = []
    current = None
    for row in reference_rows():
        if row.section != current:
            current = row.section
            out += ["", f"## `[{row.section}]`", ""]
            doc = (inspect.getdoc(_SECTIONS[row.section]) or "").splitlines()[0]
            out += [doc, ""]
            out += ["| key | type | allowed | default | meaning |", "|---|---|---|---|---|"]
        default = f"`{row.default}`" + (f" (`--preset paper`: `{row.paper}`)" if row.paper else "")
        out.append(
            f"| `{row.key}` | {row.kind} | {_cell(row.allowed)} | {_cell(default)} | "
            f"{_cell(row.meaning)} |"
        )
    out += ["", f"## Retired in eea {RETIRED_IN}", ""]
    out += [
        "These keys are refused in a configuration file; a run recorded with them resumes "
        "where its value is what eea keeps (`eea.config.retired`).",
        "",
        "| key | why |",
        "|---|---|",
    ]
    out += [f"| `[{r.section}] {r.key}` | {_cell(r.why)} |" for r in RETIRED]
    return "\n".join(out).lstrip("\n") + "\n"
