"""How often find_missing names the undeclared difference (issue 42's goal: 80%).

    python examples/experiments/additions_table.py --runs DIR [DIR ...] [--truths DIR]

For each run directory (a kept equal-trials pair, or a run), the differences its hidden
target has and no unknown declares (``[[target.model]]`` in the run's ``truth.toml``; a
kept pair without one takes it from ``--truths``, a directory of runs of the same pairs),
and the additions of its last pass (passes.csv ``added``): a difference is *named* where an
addition has its kind and entity (``"*"`` for a difference on every entity) and a value
within 10% of the kind's range in `eea.cycle.additions.LIBRARY` (a factor range times the
model's own value). Prints one row per run and the share named.
"""

from __future__ import annotations

import argparse
import csv
import tomllib
from pathlib import Path

from eea.config import load_config
from eea.cycle.additions import LIBRARY, parse
from eea.robot.build import robot_for
from eea.robot.reality import model_value

SHARE = 0.10
"""A value within this share of its kind's range is right."""


def truth_of(run: Path, truths: Path | None) -> list[dict]:
    """The run's ``[[target.model]]`` tables (its own truth.toml, else --truths')."""
    for folder in (run, *(() if truths is None else (truths / run.name,))):
        path = folder / "truth.toml"
        if path.exists():
            return tomllib.loads(path.read_text()).get("target", {}).get("model", [])
    raise SystemExit(f"additions_table: no truth.toml for {run} (give --truths)")


def named(run: Path, truths: Path | None) -> list[tuple[str, bool]]:
    """(difference, named) for each undeclared difference of the run's target."""
    rows = list(csv.DictReader(open(run / "passes.csv", newline="")))
    added = parse(rows[-1].get("added")) if rows else ()
    model = robot_for(load_config(run / "config.toml")).model
    out = []
    for table in truth_of(run, truths):
        kind = table["kind"]
        key = next(k for k in table if k not in ("kind", "value"))
        name, value = table[key], table["value"]
        value = value[0] if isinstance(value, list) else value
        low, high, factor = LIBRARY.get(kind, (0.0, 0.0, False))
        scale = model_value(model, kind, ["*"] if name == "*" else [name]) if factor else 1.0
        width = (high - low) * scale
        hit = any(
            a.kind == kind and a.name == name and abs(a.value[0] - value) <= SHARE * width
            for a in added
        )
        out.append((f"{kind} {name} {value:g}", hit))
    return out


def main() -> None:
    """Print each run's differences, whether they were named, and the share."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", type=Path, required=True)
    parser.add_argument("--truths", type=Path, help="runs of the same pairs with truth.toml")
    args = parser.parse_args()
    total = hits = 0
    for root in args.runs:
        runs = sorted(p for p in root.iterdir() if (p / "passes.csv").exists())
        for run in runs or [root]:
            rows = named(run, args.truths)
            added = list(csv.DictReader(open(run / "passes.csv", newline="")))[-1]["added"]
            marks = "; ".join(f"{d} ({'named' if h else 'not'})" for d, h in rows)
            print(f"{run.name}: {marks or 'none'} | added: {added or 'nothing'}")
            total += len(rows)
            hits += sum(h for _, h in rows)
    print(f"named: {hits} of {total} differences ({hits / max(total, 1):.0%})")


if __name__ == "__main__":
    main()
