"""The estimation searches on the shipped Ant, whose target has a difference not modelled.

Eight trials of random controllers (60 steps each) on the Ant example's hidden target
(`examples/robots/ant/target.toml`: five declared unknowns of four kinds, plus a hip gear
the estimation does not model), then each optimizer chained over passes 1..6 on the first
pass + 2 trials: fitness, decoded values and their errors after each pass.

    python examples/experiments/ant_estimation.py [--optimizers ga multistart] [--passes 6]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.robot.build import robot_for
from eea.robot.simparams import estimation_space
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget, load_target

HERE = Path(__file__).parents[1] / "robots" / "ant"


def main() -> None:
    """Print one line per optimizer and pass."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--optimizers", nargs="+", default=["ga", "multistart"])
    parser.add_argument("--passes", type=int, default=6)
    parser.add_argument("--steps", type=int, default=60)
    args = parser.parse_args()
    base = load_config(HERE / "ant.toml")
    ant = robot_for(base)
    engine = make_engine("auto", 1)
    spec = load_target(str(HERE / "target.toml"))
    target = SimulatedTarget(ant, spec, engine)
    space = estimation_space(base, ant)
    truth = spec.truth(ant, space)
    print("parameters", space.names, "truth", truth)
    rng = np.random.default_rng(3)
    trials = args.passes + 2
    recordings = [
        target.trial(rng.uniform(-1, 1, ant.shape.weights), args.steps) for _ in range(trials)
    ]
    for name in args.optimizers:
        config = base.replace("estimation", optimizer=name)
        start, t0 = None, time.perf_counter()
        for p in range(1, args.passes + 1):
            found = estimate(
                Problem.build(config, ant),
                engine,
                recordings[: p + 2],
                np.random.default_rng(p),
                start,
            )
            start = found.genome
            values = space.decode(found.genome)[0]
            print(
                f"{name} pass {p} ({p + 2} trials): fitness {found.fitness:.6f}, values "
                f"{np.round(values, 3).tolist()}, errors "
                f"{np.round(np.abs(values - truth), 3).tolist()}, "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )


if __name__ == "__main__":
    main()
