"""Recorded runs re-estimated chained with other estimation settings, against their own.

Each finished run of a simulated target (a directory with truth.toml) is re-estimated on
its own trials, pass after pass, as a run with the settings of ``--overlay`` (a TOML file
laid over the run's configuration, e.g. ``[[estimation.trial_parameters]]``) would have
estimated them (`eea.study.random_targets.chain_scores`: pass q sees trials 1..q and
starts from this search's own pass q - 1). Printed per run, and summed up over the runs:
the mean mass error after 5 and after 10 trials (or the last pass), the runs' own
estimates (read from passes.csv) against the re-estimates. The scores are kept in
``--out`` (a JSON file), so a stopped benchmark resumes where it stopped.

    python examples/experiments/rechain.py --overlay FILE.toml --out SCORES.json \
        [--passes 10] [--optimizer multistart] [--workers 2] RUN [RUN ...]
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.runs.targets import read_truth
from eea.study.random_targets import chain_scores


def own_errors(run: Path) -> list[float]:
    """The run's own mean mass error after every pass (kg), from passes.csv."""
    problem = Problem.build(load_config(run / "config.toml"))
    space = problem.space
    truth = read_truth(run).truth(problem.robot, space)
    rows = read_passes(run)
    est = [np.array([row[n] for n in space.names]) for row in rows]
    return [float(np.abs(e - truth)[space.is_mass].mean()) for e in est]


def _job(args: tuple) -> tuple[str, dict]:
    run, overlay, optimizer, passes = args
    scores = chain_scores(Path(run), make_engine("auto", 1), optimizer, passes, overlay)
    return run, scores


def main() -> None:
    """Re-estimate what ``--out`` lacks, then print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="finished runs of simulated targets")
    parser.add_argument("--overlay", required=True, help="TOML laid over each run's config")
    parser.add_argument("--out", required=True, help="JSON file of the scores (resumed)")
    parser.add_argument("--passes", type=int, default=10)
    parser.add_argument("--optimizer", default="multistart")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    out = Path(args.out)
    scores = json.loads(out.read_text()) if out.exists() else {}
    todo = [
        (r, args.overlay, args.optimizer, args.passes)
        for r in args.runs
        if Path(r).name not in scores
    ]
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        for run, found in pool.map(_job, todo):
            scores[Path(run).name] = found
            tmp = out.with_suffix(".tmp")
            tmp.write_text(json.dumps(scores, indent=1))
            tmp.replace(out)
            print(f"{Path(run).name}: re-estimated in {found['seconds']:.0f} s", flush=True)
    own, new = [], []
    print(
        "| run | own after 5 / last (kg) | re-estimated after 5 / last (kg) | lags exact (last) |"
    )
    print("|---|---|---|---|")
    for run in args.runs:
        name = Path(run).name
        if name not in scores:
            continue
        mine = own_errors(Path(run))[: args.passes]
        theirs = [p["mean_mass_error"] for p in scores[name]["passes"]]
        k = min(5, len(theirs)) - 1
        own.append((mine[k], mine[-1]))
        new.append((theirs[k], theirs[-1]))
        lags = scores[name]["passes"][-1]["lags_exact"]
        print(
            f"| {name} | {mine[k]:.3f} / {mine[-1]:.3f} | "
            f"{theirs[k]:.3f} / {theirs[-1]:.3f} | {lags} |"
        )
    if own:
        a, b = np.array(own), np.array(new)
        print(
            f"\n{len(own)} runs, mean after 5 / last: own {a[:, 0].mean():.3f} / "
            f"{a[:, 1].mean():.3f} kg, re-estimated {b[:, 0].mean():.3f} / "
            f"{b[:, 1].mean():.3f} kg; "
            f"median last {np.median(a[:, 1]):.3f} -> {np.median(b[:, 1]):.3f}, worst last "
            f"{a[:, 1].max():.3f} -> {b[:, 1].max():.3f}; better at the last pass in "
            f"{int((b[:, 1] < a[:, 1]).sum())} of {len(own)}"
        )


if __name__ == "__main__":
    main()
