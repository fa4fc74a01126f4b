"""Transfer test: explore in a simulator that is wrong by a known amount, try on the target.

Measures what robust exploration is for, without an estimation in the way: the simulator
is the hidden target with every mass moved by N(0, ERROR_SD) kg (kept in the estimation's
range) and the true lags. For each seed it explores with the configuration's exploration
settings (plain or ensemble), predicts C's distance with a fresh ensemble draw, and runs
C on the target. Prints one line per seed and the mean target / predicted ratio.

    python examples/experiments/transfer_test.py --config FILE --target FILE \
        --error-sd 0.3 --seeds 1 2 3 [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from eea.config import load_config
from eea.cycle.ensemble import member_source
from eea.cycle.exploration import explore, predict
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.robot.build import build_robot
from eea.robot.simparams import SimParams
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget, load_target
from eea.search.base import ENSEMBLE, EXPLORATION, PREDICTION, pass_rng


def main() -> None:
    """Run the test and print its lines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", help="TOML configuration ([robot], [exploration])")
    parser.add_argument("--target", default="paper", help="hidden target (paper or FILE)")
    parser.add_argument("--error-sd", type=float, default=0.3, help="mass error SD (kg)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    config = load_config(args.config)
    robot = build_robot(config.robot)
    engine = make_engine(config.run.engine, args.threads)
    spec_t = load_target(args.target, config.estimation.max_lag)
    target = SimulatedTarget(robot, spec_t, engine)
    problem = Problem.build(config, robot)
    ens = problem.ensemble
    rows = []
    for seed in args.seeds:
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(99,)))
        masses = spec_t.masses + rng.normal(0.0, args.error_sd, 9)
        masses = np.clip(masses, ens.low_masses, ens.high_masses)
        sim = SimParams(masses[None], spec_t.lags[None])
        members = None
        if ens.size > 1:
            members = member_source(ens, sim, None, pass_rng(seed, 1, ENSEMBLE))
        found = explore(problem, engine, sim, pass_rng(seed, 1, EXPLORATION), members=members)
        twin = float(forward_distance(engine.rollout(robot, sim, found.genome[None], 1000).com[0]))
        if members is None:
            pred, sd = twin, 0.0
        else:
            draw = member_source(ens, sim, None, pass_rng(seed, 1, PREDICTION))
            pred, sd = predict(problem, engine, found.genome, draw)
        real = target.trial(found.genome, config.exploration.steps).distance
        rows.append(
            {
                "seed": seed,
                "sim": twin,
                "predicted": pred,
                "predicted_sd": sd,
                "target": real,
                "ratio": real / pred,
            }
        )
        if not args.json:
            print(
                f"seed {seed}: sim {twin:6.2f}  predicted {pred:6.2f} ± {sd:4.2f}  "
                f"target {real:6.2f}  target / predicted {real / pred:5.2f}",
                flush=True,
            )
    ratio = float(np.mean([r["target"] for r in rows]) / np.mean([r["predicted"] for r in rows]))
    if args.json:
        print(json.dumps({"rows": rows, "mean_ratio": ratio}, indent=1))
    else:
        print(f"mean target / mean predicted: {ratio:.2f}")


if __name__ == "__main__":
    main()
