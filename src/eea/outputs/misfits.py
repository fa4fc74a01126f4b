"""What the report and a run's closing lines say of the misfit check (docs/spec.md §16)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from eea.config import Config
from eea.cycle.hedge import HEDGED
from eea.runs.checkpoint import trailing_misfits
from eea.runs.runner import read_run
from eea.runs.store import read_passes


def _fits(row: dict[str, Any]) -> str:
    values = str(row.get("misfit_searches") or "").split()
    return ", ".join(f"{float(v):.4f}" for v in values)


def misfit_lines(rows: list[dict[str, Any]], config: Config) -> list[str]:
    """One line on whether the declared model explains the trials (none: check off).

    Says when ``[run] misfit_stop`` ended the run, or the last pass's estimate is a
    confirmed ``misfit`` or ``unconverged``; nothing where it fits.
    """
    if not rows or "misfit_searches" not in rows[0]:
        return []
    last = rows[-1]
    status, p = last["estimate_status"], int(last["pass"])
    run_of = trailing_misfits(rows)
    stop = config.run.misfit_stop
    if stop and run_of >= stop:
        return [
            f"stopped after pass {p}: no declared simulator explains the target's trials "
            f"(a misfit in the last {run_of} passes, independent searches agreeing: "
            f"{_fits(last)}); declare what differs ([[estimation.parameters]]) or mend the "
            "model, then start again"
        ]
    if status == "misfit":
        return [
            f"the estimate is a misfit in pass {p}: independent searches agree on a fit "
            f"({_fits(last)}) short of the target's, so a difference no unknown declares "
            "remains"
        ]
    if status == "unconverged":
        return [
            f"the estimate is unconverged in pass {p}: independent searches disagree "
            f"({_fits(last)}); more trials or a larger [estimation] budget may find the fit"
        ]
    return []


def misfit_section(dirs: list[Path]) -> list[str]:
    """The report's section on the misfit check (nothing where no run had it)."""
    checked = []
    for d in dirs:
        rows = read_passes(d)
        if rows and "misfit_searches" in rows[0]:
            checked.append((d.name, rows, read_run(d)[0]))
    if not checked:
        return []
    lines = [
        "## Does the declared model explain the target?",
        "",
        f'`[estimation] misfit_check = "restarts"` looked into every estimate of {len(checked)} '
        "run(s) that fitted the trials worse than the target fits itself (docs/spec.md §16): "
        "`misfit` where independent searches agree on the shortfall (no declared simulator "
        "explains the trials), `unconverged` where they disagree (the search's).",
        "",
    ]
    for name, rows, config in checked:
        statuses = [str(r["estimate_status"]) for r in rows]
        counts = ", ".join(
            f"{s} {statuses.count(s)}" for s in ("ok", "ambiguous", "unconverged", "misfit")
        )
        said = misfit_lines(rows, config)
        hedge = hedge_text(rows)
        lines.append(
            f"- `{name}`: passes {counts}"
            + (f"; {said[0]}" if said else "")
            + (f"; {hedge}" if hedge else "")
        )
    return [*lines, ""]


def hedge_text(rows: list[dict[str, Any]]) -> str:
    """Where ``[exploration] hedge`` explored outside the estimate, and the champion's source.

    Empty for a run without the hedge; else, for example, ``the hedge explored in the
    prior (domain randomisation) in pass 3, the unchanged model in pass 4; the champion
    (pass 5) came from the estimate``.
    """
    if not rows or "explored_from" not in rows[0]:
        return ""
    source = {int(r["pass"]): str(r["explored_from"]) for r in rows}
    elsewhere = [(p, s) for p, s in source.items() if s != "estimate"]
    if not elsewhere:
        return "the hedge never left the estimate"
    where = ", ".join(f"the {HEDGED[s]} in pass {p}" for p, s in elsewhere)
    best = int(rows[-1]["best_pass"])
    came = f"; the champion (pass {best}) came from the {HEDGED[source[best]]}" if best else ""
    return f"the hedge explored in {where}{came}"
