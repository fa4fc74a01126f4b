"""Estimation benchmark: every optimizer on the same recorded trials of a replication.

For each finished run of a replication and each optimizer, the estimation is re-run
chained over passes 1..N on that run's own target trials (`eea estimate --chain`): what a
run with that optimizer would have estimated from the same data. Results go to a JSON
file, one entry per (run, optimizer), written as each finishes, so a stopped benchmark
picks up where it was; ``--table`` prints the mass and lag errors after the given passes.

    python examples/experiments/estimation_benchmark.py REPLICATION_DIR --out FILE.json \
        [--optimizers ga multistart] [--passes 20] [--table 3 5 20] \
        [--runs run_000 ...]

Two benchmarks writing different ``--out`` files over disjoint ``--runs`` use two cores;
``--merge A.json B.json`` prints the table of both.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.study.offline import estimate_offline


def main() -> None:
    """Run what is missing, then print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("replication")
    parser.add_argument("--out", required=True)
    parser.add_argument("--optimizers", nargs="+", default=["ga", "multistart"])
    parser.add_argument("--passes", type=int, default=20)
    parser.add_argument("--table", type=int, nargs="+", default=[3, 5, 20])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--runs", nargs="*", help="only these run directories (names)")
    parser.add_argument("--merge", nargs="*", default=[], help="more result files for the table")
    parser.add_argument("--plot", help="PNG: mean mass and lag error over passes per optimizer")
    args = parser.parse_args()
    out = Path(args.out)
    results = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", args.threads)
    runs = sorted(
        d
        for d in Path(args.replication).glob("run_*")
        if (d / "passes.csv").exists() and len(read_passes(d)) >= args.passes
    )
    if args.runs:
        runs = [d for d in runs if d.name in args.runs]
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
    for extra in args.merge:
        results.update(json.loads(Path(extra).read_text()))
    print(table(results, args.optimizers, args.table))
    print()
    print(per_body(results, args.optimizers, args.table))
    if args.plot:
        plot(results, args.optimizers, args.plot)


def table(results: dict, optimizers: list[str], passes: list[int]) -> str:
    """Mean mass and lag error after each of ``passes`` per optimizer, and wall time."""
    lines = [
        "| optimizer | runs | "
        + " | ".join(f"mass error after {p} (kg) | lag error after {p}" for p in passes)
        + " | seconds per chained run |",
        "|---|---|" + "---|---|" * len(passes) + "---|",
    ]
    for name in optimizers:
        rows = [v for k, v in results.items() if k.endswith(f"/{name}")]
        if not rows:
            continue
        cells = []
        for p in passes:
            mass = [r["history"][p - 1]["mean_mass_error"] for r in rows if len(r["history"]) >= p]
            lag = [r["history"][p - 1]["mean_lag_error"] for r in rows if len(r["history"]) >= p]
            sd = np.std(mass, ddof=1) if len(mass) > 1 else 0.0
            cells += [f"{np.mean(mass):.3f} ± {sd:.3f}", f"{np.mean(lag):.2f}"]
        secs = np.mean([r["seconds"] for r in rows])
        lines.append(f"| {name} | {len(rows)} | " + " | ".join(cells) + f" | {secs:.0f} |")
    return "\n".join(lines)


def per_body(results: dict, optimizers: list[str], passes: list[int]) -> str:
    """Mean error of each body's mass after each of ``passes``, per optimizer."""
    lines = [
        "| optimizer | after | " + " | ".join(f"body {b}" for b in range(1, 10)) + " |",
        "|---|---|" + "---|" * 9,
    ]
    for name in optimizers:
        rows = [v for k, v in results.items() if k.endswith(f"/{name}")]
        for p in passes:
            errs = np.array(
                [r["history"][p - 1]["mass_errors"] for r in rows if len(r["history"]) >= p]
            )
            if len(errs):
                cells = " | ".join(f"{e:.2f}" for e in errs.mean(axis=0))
                lines.append(f"| {name} | {p} trials | {cells} |")
    return "\n".join(lines)


def plot(results: dict, optimizers: list[str], path: str) -> None:
    """Mean mass error (log scale, band: min-max over runs) and mean lag error per pass."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    mass_ax, lag_ax = fig.subplots(1, 2)
    for name in optimizers:
        rows = [v["history"] for k, v in results.items() if k.endswith(f"/{name}")]
        if not rows:
            continue
        n = min(len(h) for h in rows)
        mass = np.array([[h[p]["mean_mass_error"] for p in range(n)] for h in rows])
        lag = np.array([[h[p]["mean_lag_error"] for p in range(n)] for h in rows])
        passes = np.arange(1, n + 1)
        (line,) = mass_ax.plot(passes, mass.mean(axis=0), label=f"{name} ({len(rows)} runs)")
        mass_ax.fill_between(
            passes, mass.min(axis=0), mass.max(axis=0), alpha=0.15, color=line.get_color()
        )
        lag_ax.plot(passes, lag.mean(axis=0), color=line.get_color(), label=name)
    mass_ax.set(
        yscale="log",
        xlabel="target trials",
        ylabel="mean mass error (kg)",
        title="masses (band: best and worst run)",
    )
    mass_ax.axhline(0.15, color="grey", lw=0.8, ls=":", label="goal after 5 trials")
    mass_ax.axhline(0.05, color="grey", lw=0.8, ls="--", label="goal after 20 trials")
    lag_ax.set(xlabel="target trials", ylabel="mean lag error (steps)", title="lags")
    mass_ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
