"""How the estimation fitness falls off around the truth: one run's recorded trials.

For the first N trials of a run with a known truth (truth.toml), the rolling mean metric
of the true simulator (exactly 1) and of simulators that move one body's mass by +d kg,
or every mass by Gaussian noise of SD s, for several header lengths: how much the metric
can tell a 0.01 kg error from a 0.3 kg one.

    python examples/experiments/landscape_probe.py RUN_DIR [--trials 20] \
        [--headers 20 100] --out FILE.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.robot.build import robot_for
from eea.robot.simparams import estimation_space
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.targets import read_truth

DELTAS = (0.0, 0.01, 0.05, 0.1, 0.3)
SDS = (0.02, 0.05, 0.1, 0.2, 0.5)


def main() -> None:
    """Print and write the fitness of each probe."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--headers", type=int, nargs="+", default=[20, 100])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    run = Path(args.run)
    config = load_config(run / "config.toml")
    robot = robot_for(config)
    engine = make_engine("auto", 1)
    recordings = [Ledger(run).read(i)[0] for i in range(1, args.trials + 1)]
    truth = read_truth(run)
    assert truth is not None, "the run needs a truth.toml"
    result: dict = {"run": str(run), "trials": args.trials, "headers": {}}
    for header in args.headers:
        c = config.replace("estimation", header=header)
        space = estimation_space(c, robot)
        true = truth.truth(robot, space)
        evaluate = estimation_fitness(Problem.build(c, robot), engine, recordings)
        mass = np.flatnonzero(space.is_mass)
        one_body = {}
        for d in DELTAS:
            genomes = []
            for b in mass:
                v = true.copy()
                v[b] = np.clip(v[b] + d, space.low[b], space.high[b])
                genomes.append(space.encode(v)[0])
            one_body[str(d)] = evaluate(np.array(genomes))[0].tolist()
        rng = np.random.default_rng(0)
        every = {}
        for sd in SDS:
            genomes = []
            for _ in range(5):
                v = true.copy()
                v[mass] = np.clip(v[mass] + rng.normal(0.0, sd, len(mass)), 0, space.high[mass])
                genomes.append(space.encode(v)[0])
            every[str(sd)] = evaluate(np.array(genomes))[0].tolist()
        result["headers"][str(header)] = {"one_body_plus_d": one_body, "every_body_sd": every}
        print(f"header {header}:")
        for d, f in one_body.items():
            print(f"  one body +{float(d):.2f} kg: mean fitness {np.mean(f):.5f}")
        for sd, f in every.items():
            print(f"  every body, SD {float(sd):.2f} kg: mean fitness {np.mean(f):.5f}")
    Path(args.out).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
