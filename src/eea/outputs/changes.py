"""What the report and a run's closing lines say of a target that changed (docs/spec.md §15)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from eea.cycle.fault import heading
from eea.runs.store import read_passes


def changes(rows: list[dict[str, Any]]) -> list[str]:
    """One line per change the check found in a run's rows: the pass, trial and what broke.

    Empty for a run without the check (no ``change_detected`` column) or without a change.
    The diagnosis given is the last pass's (the best informed: the most trials after it).
    """
    if not rows or "change_detected" not in rows[0]:
        return []
    found = [r for r in rows if r["change_detected"]]
    if not found:
        return []
    named = rows[-1].get("change_diagnosis") or ""
    said = heading(named.split()[0]) if named else "what broke"
    passes = ", ".join(
        f"pass {int(r['pass'])} (retest scored {r['change_score']:.3g})" for r in found
    )
    return [
        f"the target changed: found in {passes}; the estimation fits trials "
        f"{int(rows[-1]['change_since'])} on; {said}: {named or 'not named'}"
    ]


def changes_section(dirs: list[Path]) -> list[str]:
    """The report's section on changes of the target (nothing where no run checked)."""
    rows = {d.name: read_passes(d) for d in dirs}
    found = [(name, line) for name, r in rows.items() for line in changes(r)]
    checked = [name for name, r in rows.items() if r and "change_detected" in r[0]]
    if not checked:
        return []
    lines = [
        "## Changes of the target",
        "",
        f'`[trial] change_check = "retest"` retried the champion in every pass of {len(checked)} '
        "run(s) (docs/spec.md §15). After a change a run's champion is the farthest trial "
        "after it (passes.csv `best_target_distance`), not the farthest trial of all.",
        "",
    ]
    if not found:
        return [*lines, "No change found.", ""]
    return [*lines, *(f"- `{name}`: {line}" for name, line in found), ""]
