"""What the health rule's tilt forbids: explorations with and without it, and how far they lean.

For each seed, one exploration of the configuration in the robot's own model (its default
simulator) under the configuration's health rule, and one with the tilt left out of it
(``max_tilt = 180``, the height kept). The second's champion is then run again under rules
of 60, 75, 90, 120 and 150 degrees: the step at which each one ends it (-1: never) says how
far it leans, and past 90 degrees it has turned over. Prints a table and writes a JSON.

    python examples/experiments/tilt_check.py --config \
        docs/results/measurements/equal_trials/ant_trust_fit.toml --seeds 1 2 3 4 5 6 7 8 \
        --out docs/results/measurements/equal_trials/ant_tilt_check.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.exploration import explore
from eea.cycle.problem import Problem
from eea.robot.simparams import SimParams
from eea.rollout import make_engine
from eea.search.base import pass_rng

RULES = (60.0, 75.0, 90.0, 120.0, 150.0)
"""The tilts (degrees) the unrestricted champion is judged under."""

STREAM = 9_000
"""The exploration's generator stream: (seed, STREAM, 0), the same with and without tilt."""


def main() -> None:
    """Explore with and without the tilt for each seed; print and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    base = load_config(args.config).replace("run", threads=1)
    engine = make_engine("auto", 1)
    steps = base.exploration.steps
    rows = []
    for seed in args.seeds:
        row: dict[str, object] = {"seed": seed, "rule_tilt": base.robot.max_tilt}
        for name, tilt in (("with_tilt", base.robot.max_tilt), ("without_tilt", 180.0)):
            problem = Problem.build(base.replace("robot", max_tilt=tilt))
            sim = SimParams.default(problem.robot, fields=problem.space.fields)
            found = explore(problem, engine, sim, pass_rng(seed, STREAM, 0))
            row[name] = found.fitness
            genome = found.genome[None, :]
        ends = {}
        for rule in RULES:
            judged = Problem.build(base.replace("robot", max_tilt=rule)).robot
            ends[str(rule)] = int(engine.rollout(judged, sim, genome, steps).fell[0])
        row["without_tilt_ends_at"] = ends
        rows.append(row)
        rules = ", ".join(f"{r:g}" for r in RULES)
        at = ", ".join(str(ends[str(r)]) for r in RULES)
        print(
            f"seed {seed}: with the tilt {row['with_tilt']:.2f} m, without "
            f"{row['without_tilt']:.2f} m; the second ended under {rules} degrees at step {at}",
            flush=True,
        )
    with_tilt = np.array([r["with_tilt"] for r in rows])
    without = np.array([r["without_tilt"] for r in rows])
    over = {
        str(rule): sum(r["without_tilt_ends_at"][str(rule)] >= 0 for r in rows) for rule in RULES
    }
    summary = {
        "config": args.config,
        "steps": steps,
        "mean_with_tilt": float(with_tilt.mean()),
        "mean_without_tilt": float(without.mean()),
        "without_tilt_past": over,
        "runs": rows,
    }
    Path(args.out).write_text(json.dumps(summary, indent=1) + "\n")
    print(
        f"mean: with the tilt {with_tilt.mean():.2f} m, without {without.mean():.2f} m; the "
        f"champions without it past "
        + ", ".join(f"{r:g} degrees: {over[str(r)]} of {len(rows)}" for r in RULES)
    )


if __name__ == "__main__":
    main()
