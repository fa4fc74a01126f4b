"""Estimation benchmark: every optimizer on the same recorded trials of a replication.

For each finished run of a replication and each optimizer, the estimation is re-run
chained over passes 1..N on that run's own target trials (`eea estimate --chain`): what a
run with that optimizer would have estimated from the same data. Results go to a JSON
file, one entry per (run, optimizer), written as each finishes, so a stopped benchmark
picks up where it was; ``--table`` prints the mass and lag errors after the given passes.

    python examples/experiments/estimation_benchmark.py REPLICATION_DIR --out FILE.json \
        [--optimizers ga ga_carry cmaes] [--passes 20] [--table 3 5 20]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.offline import estimate_offline
from eea.rollout import make_engine


def main() -> None:
    """Run what is missing, then print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("replication")
    parser.add_argument("--out", required=True)
    parser.add_argument("--optimizers", nargs="+", default=["ga", "ga_carry", "cmaes"])
    parser.add_argument("--passes", type=int, default=20)
    parser.add_argument("--table", type=int, nargs="+", default=[3, 5, 20])
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    out = Path(args.out)
    results = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", args.threads)
    runs = sorted(
        d for d in Path(args.replication).glob("run_*") if (d / "baselines.json").exists()
    )
    for run in runs:
        for name in args.optimizers:
            key = f"{run.name}/{name}"
            if key in results:
                continue
            found = estimate_offline(run, engine, args.passes, optimizer=name, chain=True)
            results[key] = {"seconds": found.seconds, "history": found.history}
            tmp = out.with_suffix(".tmp")
            tmp.write_text(json.dumps(results, indent=1))
            tmp.replace(out)
            print(
                f"{key}: mean mass error {found.history[-1]['mean_mass_error']:.3f} kg "
                f"after pass {args.passes}, {found.seconds:.0f} s",
                flush=True,
            )
    print(
        "| optimizer | runs | "
        + " | ".join(f"mass error after {p} (kg) | lag error after {p}" for p in args.table)
        + " | seconds |"
    )
    print("|---|---|" + "---|---|" * len(args.table) + "---|")
    for name in args.optimizers:
        rows = [v for k, v in results.items() if k.endswith(f"/{name}")]
        if not rows:
            continue
        cells = []
        for p in args.table:
            mass = [r["history"][p - 1]["mean_mass_error"] for r in rows if len(r["history"]) >= p]
            lag = [r["history"][p - 1]["mean_lag_error"] for r in rows if len(r["history"]) >= p]
            cells += [
                f"{np.mean(mass):.3f} ± {np.std(mass, ddof=1) if len(mass) > 1 else 0:.3f}",
                f"{np.mean(lag):.2f}",
            ]
        secs = np.mean([r["seconds"] for r in rows])
        print(f"| {name} | {len(rows)} | " + " | ".join(cells) + f" | {secs:.0f} |")


if __name__ == "__main__":
    main()
