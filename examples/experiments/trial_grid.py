"""How fine the grid of a trial parameter must be: one pass of finished runs redone.

For each finished run of a simulated target with ``[[estimation.trial_parameters]]``
(a directory with truth.toml), pass ``--pass`` Q's estimation is made again from the
run's own state after pass Q - 1 (its estimate and final population, the trials 1..Q,
the pass's own generator) with each ``--levels`` value of ``[estimation] trial_levels``
in turn; at the run's own levels it gives the run's pass-Q estimate bit for bit. Printed
and written per run and level: the mean mass error of the estimate (kg), its profiled
fitness, the truth's profiled fitness at those levels, and the seconds it took. With
``--profile N`` also each trial's fit against the (first) trial parameter on a grid of N
values, for the truth and for the run's own pass-Q estimate: where the profile is a step
function (contact events), a grid coarser than its plateaus misses the truth's.

    python examples/experiments/trial_grid.py --out FILE.json [--pass 10] \
        [--levels 7 25] [--profile 241] RUN [RUN ...]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness, trial_profile
from eea.rollout import Engine, make_engine
from eea.runs.ledger import Ledger
from eea.runs.store import read_passes
from eea.runs.targets import read_truth
from eea.search.base import ESTIMATION, pass_rng
from eea.study.random_targets import trials_through


def _loaded(run: Path, q: int, levels: int) -> tuple[Problem, list, np.ndarray]:
    """The run's problem at ``levels`` grid values, its trials 1..Q and its truth (p,)."""
    config = load_config(run / "config.toml").replace("estimation", trial_levels=levels)
    problem = Problem.build(config)
    truth_spec = read_truth(run)
    if truth_spec is None or problem.trials is None:
        raise SystemExit(f"{run}: needs a truth.toml and [[estimation.trial_parameters]]")
    recordings = [Ledger(run).read(i)[0] for i in range(1, trials_through(run, q) + 1)]
    return problem, recordings, truth_spec.truth(problem.robot, problem.space)


def redo(run: Path, q: int, levels: int, engine: Engine) -> dict[str, float]:
    """Pass ``q`` of ``run`` estimated again at ``levels`` grid values."""
    problem, recordings, truth = _loaded(run, q, levels)
    config, space = problem.config, problem.space
    before = np.load(run / f"pass_{q - 1:03d}.npz")
    t0 = time.perf_counter()
    found = estimate(
        problem,
        engine,
        recordings,
        pass_rng(config.run.seed, q, ESTIMATION),
        before["estimate"],
        carried=before["estimation_population"],
    )
    seconds = time.perf_counter() - t0
    error = np.abs(space.decode(found.genome)[0] - truth)[space.is_mass].mean()
    truth_fit = estimation_fitness(problem, engine, recordings)(space.encode(truth))[0][0]
    return {
        "mean_mass_error": float(error),
        "fitness": float(found.fitness),
        "truth_fitness": float(truth_fit),
        "seconds": seconds,
    }


def profile(run: Path, q: int, n: int, engine: Engine) -> dict[str, list]:
    """Each trial's fit against the first trial parameter on ``n`` values: truth, estimate.

    Returns:
        ``grid`` (n,), and for ``truth`` and ``estimate`` the (n, c) fits as lists.
    """
    problem, recordings, truth = _loaded(run, q, n)
    space, trials = problem.space, problem.trials
    assert trials is not None
    row = read_passes(run)[q - 1]
    genomes = {
        "truth": space.encode(truth),
        "estimate": space.encode(np.array([row[k] for k in space.names])),
    }
    out: dict[str, list] = {"grid": trials.grid[0].tolist()}
    for name, genome in genomes.items():
        out[name] = trial_profile(problem, engine, recordings, genome).tolist()
    return out


def main() -> None:
    """Redo what ``--out`` lacks and print every run's figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True, help="JSON file of the results (resumed)")
    parser.add_argument("--pass", dest="q", type=int, default=10)
    parser.add_argument("--levels", type=int, nargs="*", default=[7, 25])
    parser.add_argument("--profile", type=int, default=0, help="values of the profile grid")
    args = parser.parse_args()
    out = Path(args.out)
    doc = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", 1)
    for name in args.runs:
        run = Path(name)
        entry = doc.setdefault(run.name, {"pass": args.q, "levels": {}})
        for levels in args.levels:
            if str(levels) not in entry["levels"]:
                entry["levels"][str(levels)] = redo(run, args.q, levels, engine)
                out.write_text(json.dumps(doc, indent=1) + "\n")
            r = entry["levels"][str(levels)]
            print(
                f"{run.name} pass {args.q}, {levels} levels: mass error {r['mean_mass_error']:.4f} "
                f"kg, fitness {r['fitness']:.5f}, truth {r['truth_fitness']:.5f}, "
                f"{r['seconds']:.0f} s",
                flush=True,
            )
        if args.profile and "profile" not in entry:
            entry["profile"] = profile(run, args.q, args.profile, engine)
            out.write_text(json.dumps(doc, indent=1) + "\n")
    rows = [e["levels"] for e in doc.values()]
    for levels in args.levels:
        errors = [r[str(levels)]["mean_mass_error"] for r in rows if str(levels) in r]
        print(f"{levels} levels: mean mass error {np.mean(errors):.4f} kg over {len(errors)} runs")


if __name__ == "__main__":
    main()
