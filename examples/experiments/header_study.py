"""Where the information is: estimation error against the header length, same trials.

For each finished run of a replication, one estimation pass is run on the run's first N
recorded trials with ``[estimation] header`` set to each length, from random genomes (no
seed genome: a seeded pass mostly keeps the run's own estimate, which was found with the
paper's header), with the run's seed and pass N's generator; the rest of the
configuration is the run's. Results go to a JSON file as each finishes (a stopped study
picks up where it was).

    python examples/experiments/header_study.py REPLICATION_DIR --out FILE.json
        [--headers 20 50 100 200] [--passes 5 20] [--optimizer ga] [--runs run_000 ...]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.robot.build import robot_for
from eea.robot.simparams import estimation_space
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.runner import read_run
from eea.runs.store import read_passes
from eea.runs.targets import read_truth
from eea.search.base import ESTIMATION, pass_rng
from eea.study.offline import offline_config


def unseeded(run: Path, engine, p: int, cfg: Path, optimizer: str) -> dict:
    """One unseeded estimation pass on the first ``p`` trials; errors against the truth."""
    config = offline_config(read_run(run)[0], str(cfg), optimizer)
    robot = robot_for(config)
    recordings = [Ledger(run).read(i)[0] for i in range(1, p + 1)]
    started = time.perf_counter()
    result = estimate(
        Problem.build(config, robot), engine, recordings, pass_rng(config.run.seed, p, ESTIMATION)
    )
    seconds = time.perf_counter() - started
    truth = read_truth(run)
    assert truth is not None, f"{run} has no truth.toml"
    space = estimation_space(config, robot)
    error = np.abs(space.decode(result.genome)[0] - truth.truth(robot, space))
    mass = error[space.is_mass]
    return {
        "mean_mass_error": float(mass.mean()),
        "mass_errors": [float(m) for m in mass],
        "mean_lag_error": float(error[space.is_lag].mean()),
        "fitness": result.fitness,
        "seconds": seconds,
    }


def main() -> None:
    """Run what is missing, then print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("replication")
    parser.add_argument("--out", required=True)
    parser.add_argument("--headers", type=int, nargs="+", default=[20, 50, 100, 200])
    parser.add_argument("--passes", type=int, nargs="+", default=[5, 20])
    parser.add_argument("--optimizer", default="ga")
    parser.add_argument("--runs", nargs="*")
    parser.add_argument("--merge", nargs="*", default=[])
    args = parser.parse_args()
    out = Path(args.out)
    results = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", 1)
    runs = sorted(
        d
        for d in Path(args.replication).glob("run_*")
        if (d / "passes.csv").exists() and len(read_passes(d)) >= max(args.passes)
    )
    if args.runs:
        runs = [d for d in runs if d.name in args.runs]
    with tempfile.TemporaryDirectory() as tmp:
        for run in runs:
            for header in args.headers:
                cfg = Path(tmp) / f"h{header}.toml"
                cfg.write_text(f"[estimation]\nheader = {header}\n")
                for p in args.passes:
                    key = f"{run.name}/{args.optimizer}/h{header}/p{p}"
                    if key in results:
                        continue
                    results[key] = unseeded(run, engine, p, cfg, args.optimizer)
                    tmp_out = out.with_suffix(".tmp")
                    tmp_out.write_text(json.dumps(results, indent=1))
                    tmp_out.replace(out)
                    found = results[key]
                    print(
                        f"{key}: {found['mean_mass_error']:.3f} kg, {found['seconds']:.0f} s",
                        flush=True,
                    )
    for extra in args.merge:
        results.update(json.loads(Path(extra).read_text()))
    print(
        "| header | "
        + " | ".join(f"mass error after {p} (kg) | lag error after {p}" for p in args.passes)
        + " | seconds at the last |"
    )
    print("|---|" + "---|---|" * len(args.passes) + "---|")
    for header in args.headers:
        cells, secs = [], 0.0
        for p in args.passes:
            rows = [v for k, v in results.items() if k.endswith(f"/h{header}/p{p}")]
            if not rows:
                cells += ["-", "-"]
                continue
            mass = [r["mean_mass_error"] for r in rows]
            sd = np.std(mass, ddof=1) if len(mass) > 1 else 0.0
            cells += [
                f"{np.mean(mass):.3f} ± {sd:.3f} ({len(rows)})",
                f"{np.mean([r['mean_lag_error'] for r in rows]):.2f}",
            ]
            secs = float(np.mean([r["seconds"] for r in rows]))
        print(f"| {header} | " + " | ".join(cells) + f" | {secs:.0f} |")


if __name__ == "__main__":
    main()
