"""What a run sees of a change of its target: three signals per pass, from run directories.

For each pass q >= 2 of each finished run: the **prediction gap** (pass q-1's estimate
scored on trial q alone, below its own fitness on trials 1..q-1: does the new trial's
start, the estimation's header, look as the estimate predicts?), the **walk ratio**
(trial q's distance on the target over its distance in the simulator it was explored in)
and pass q's `estimate_status` (a `misfit` once the re-estimation cannot fit every trial).
A run whose target file (`truth.toml`) schedules a `[[target.events]]` change marks the
first pass that saw it. Results go to a JSON file; the table gives, for the first pass
after a change, which signals left the range they keep on the unchanged runs given.

    python examples/experiments/damage_signals.py --out FILE.json --changed RUN ... \
        --unchanged RUN ...
"""

from __future__ import annotations

import argparse
import csv
import json
import tomllib
from pathlib import Path

import numpy as np

from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.rollout import Engine, make_engine
from eea.runs.ledger import Ledger
from eea.runs.pinned import run_robot
from eea.runs.runner import read_run
from eea.runs.store import load_pass, trials_through


def signals(run: Path, engine: Engine) -> dict:
    """The three signals of every pass from 2 on, and the first pass that saw a change."""
    rows = list(csv.DictReader(open(run / "passes.csv", newline="")))
    config, _, _ = read_run(run)
    problem = Problem.build(config, run_robot(run, config))
    ledger = Ledger(run)
    events = tomllib.loads((run / "truth.toml").read_text())["target"].get("events", [])
    out = []
    for q in range(2, len(rows) + 1):
        before, through = trials_through(run, q - 1), trials_through(run, q)
        genome = np.asarray(load_pass(run, q - 1)["estimate"])[None]
        new = [ledger.read(i)[0] for i in range(before + 1, through + 1)]
        predicted = float(estimation_fitness(problem, engine, new)(genome)[0][0])
        row = rows[q - 1]
        out.append(
            {
                "pass": q,
                "gap": float(rows[q - 2]["estimation_fitness"]) - predicted,
                "walk_ratio": float(row["target_distance"]) / float(row["sim_distance"]),
                "status": row["estimate_status"],
            }
        )
    trial = min((int(e["after_trial"]) + 1 for e in events), default=None)  # the first changed
    seen = [q for q in range(1, len(rows) + 1) if trial and trials_through(run, q) >= trial]
    return {"changed_at": seen[0] if seen else None, "passes": out}


def main() -> None:
    """Measure what is missing, then print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--changed", nargs="+", default=[], help="runs of changing targets")
    parser.add_argument("--unchanged", nargs="+", default=[], help="runs of unchanged ones")
    args = parser.parse_args()
    path = Path(args.out)
    results = json.loads(path.read_text()) if path.exists() else {}
    engine = make_engine("auto", 1)
    for group in ("changed", "unchanged"):
        for run in map(Path, getattr(args, group)):
            key = f"{group}/{run.name}"
            if key not in results and (run / "passes.csv").exists():
                results[key] = signals(run, engine)
                path.write_text(json.dumps(results, indent=1))
    calm = [p for k, v in results.items() if k.startswith("unchanged/") for p in v["passes"]]
    gap_top = max(p["gap"] for p in calm) if calm else float("nan")
    ratio_low = float(np.quantile([p["walk_ratio"] for p in calm], 0.05)) if calm else 0.0
    misfits = np.mean([p["status"] == "misfit" for p in calm]) if calm else float("nan")
    print(
        f"unchanged: {len(calm)} passes; largest gap {gap_top:.4f}, walk ratio 5% quantile "
        f"{ratio_low:.2f}, misfit in {misfits:.0%} of passes"
    )
    print("| run | gap | walk ratio | status | gap > largest | ratio < 5% | misfit |")
    print("|---|---|---|---|---|---|---|")
    for key, v in sorted(results.items()):
        if not key.startswith("changed/") or v["changed_at"] is None:
            continue
        p = next(p for p in v["passes"] if p["pass"] == v["changed_at"])
        print(
            f"| {key.split('/')[1]} | {p['gap']:.4f} | {p['walk_ratio']:.2f} | {p['status']} "
            f"| {p['gap'] > gap_top} | {p['walk_ratio'] < ratio_low} | {p['status'] == 'misfit'} |"
        )


if __name__ == "__main__":
    main()
