"""Are the masses findable once the lags are right? CMA-ES on the masses, lags at the truth.

For the first N trials of a run with a known truth (truth.toml), plain CMA-ES (the `cmaes`
package) searches the mass increases only, every lag held at its true value, from the
middle of the range (1.5 kg each, step 0.5 kg, population 20), on the rolling mean metric
at the run's header; the mean mass error of the best simulator so far is printed every
``--every`` evaluations. The same with the lags searched too (CMA-ES with margin on all
genes, ``--free-lags``) shows what the lags do to the search.

    python examples/experiments/masses_given_lags.py RUN_DIR [--trials 20] \
        [--evaluations 4000] [--free-lags] --out FILE.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from cmaes import CMA, CMAwM

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.robot.build import robot_for
from eea.robot.simparams import estimation_space
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.targets import read_truth


def main() -> None:
    """Run the search and write its trace."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--evaluations", type=int, default=4000)
    parser.add_argument("--every", type=int, default=500)
    parser.add_argument("--free-lags", action="store_true")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    run = Path(args.run)
    config = load_config(run / "config.toml")
    robot = robot_for(config)
    space = estimation_space(config, robot)
    truth_spec = read_truth(run)
    assert truth_spec is not None, "the run needs a truth.toml"
    truth = truth_spec.truth(robot, space)
    recordings = [Ledger(run).read(i)[0] for i in range(1, args.trials + 1)]
    evaluate = estimation_fitness(Problem.build(config, robot), make_engine("auto", 1), recordings)
    true_genes = space.encode(truth)[0]
    mass, lag = space.is_mass, space.is_lag
    n, lam = space.n_genes, 20
    if args.free_lags:
        steps = np.where(lag, 2.0 / (space.high - space.low), 0.0)
        bounds = np.tile([-1.0, 1.0], (n, 1))
        opt = CMAwM(np.zeros(n), 1 / 3, bounds, steps, seed=args.seed, population_size=lam)
    else:
        bounds = np.tile([-1.0, 1.0], (int(mass.sum()), 1))
        opt = CMA(np.zeros(int(mass.sum())), 1 / 3, bounds, seed=args.seed, population_size=lam)
    best_f, best = -np.inf, true_genes
    trace = []
    for k in range(lam, args.evaluations + 1, lam):
        asked = [opt.ask() for _ in range(lam)]
        if args.free_lags:
            genomes = np.clip(np.array([a[0] for a in asked]), -1, 1)
            told = [a[1] for a in asked]
        else:
            genomes = np.tile(true_genes, (lam, 1))
            genomes[:, mass] = np.array(asked)
            told = asked
        f, _ = evaluate(genomes)
        opt.tell(list(zip(told, -f)))
        if f.max() > best_f:
            best_f, best = float(f.max()), genomes[int(np.argmax(f))]
        if k % args.every == 0:
            err = np.abs(space.decode(best)[0] - truth)
            trace.append(
                {
                    "evaluations": k,
                    "fitness": best_f,
                    "mean_mass_error": float(err[mass].mean()),
                    "lag_errors": err[lag].astype(int).tolist(),
                }
            )
            print(
                f"{k} evaluations: fitness {best_f:.6f}, mean mass error "
                f"{err[mass].mean():.4f} kg, lag errors {err[lag].astype(int).tolist()}",
                flush=True,
            )
    doc = {"run": str(run), "trials": args.trials, "free_lags": args.free_lags, "trace": trace}
    Path(args.out).write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
