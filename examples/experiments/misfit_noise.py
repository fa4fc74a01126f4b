"""The misfit check on noisy targets: the runs of misfit_check.py, their trials made again noisy.

For each run directory of `misfit_check.py` (a sparse target, or the same target with
undeclared differences), the target is made noisy (`eea.study.noisy_targets.with_noise`,
the realistic level by default) and the run's first ``--passes`` controllers are tried on
it again: the first twice (a retest, so that the target's own repeat fitness bounds the
fit, as ``[trial] retests`` gives a run), the others once. The estimation then fits the
trials chained, pass by pass, as a run would (its own generators), and each pass gets
`estimate_status` alone and with the misfit check (`eea.cycle.misfit`). On a sparse target
the declared model explains the trials up to the noise, so every ``misfit`` is a false
alarm; on an undeclared one whose difference shows, it is what the check should say.

    python examples/experiments/misfit_noise.py --out FILE.json RUN_DIR ...
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.cycle.estimation import STATUS_TOLERANCE, estimate, estimate_status, repeat_fitness
from eea.cycle.misfit import check_misfit
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.rollout import make_engine
from eea.runs.runner import read_run
from eea.runs.store import atomic_write, load_pass
from eea.runs.targets import SimulatedTarget, read_truth
from eea.search.base import ESTIMATION, pass_rng
from eea.study.noisy_targets import LEVELS, with_noise


def score(run: Path, level: float, passes: int) -> dict:
    """The statuses of ``passes`` chained estimations of a run's controllers, made noisy."""
    config, _, _ = read_run(run)
    config = config.replace("estimation", misfit_check="restarts", find_missing="off")
    problem = Problem.build(config)
    engine = make_engine(config.run.engine, 1)
    spec = read_truth(run)
    target = SimulatedTarget(problem.robot, with_noise(spec, level), engine)
    steps = config.exploration.steps
    controllers = [load_pass(run, q)["controller"] for q in range(1, passes + 1)]
    first = target.trial(controllers[0], steps)
    trials = [first, target.trial(controllers[0], steps)]  # and its retest
    repeat = repeat_fitness(problem, trials)
    space = problem.space
    truth = space.encode(spec.truth(problem.robot, space))
    seed, start, carried, best = config.run.seed, None, None, -np.inf
    rows = []
    for q in range(1, passes + 1):
        if q > 1:
            trials.append(target.trial(controllers[q - 1], steps))
        found = estimate(
            problem, engine, trials, pass_rng(seed, q, ESTIMATION), start, carried=carried
        )
        tol = config.estimation.uncertainty_tolerance
        plain = estimate_status(space, found, best, tol, repeat=repeat)
        checked = check_misfit(problem, engine, trials, found, plain, best, repeat, q)
        found = checked.estimation
        start, carried, best = found.genome, found.population, max(best, found.fitness)
        truth_fit = float(estimation_fitness(problem, engine, trials)(truth)[0][0])
        rows.append(
            {
                "pass": q,
                "plain_status": plain,
                "status": checked.status,
                "searches": list(checked.searches),
                "truth_fitness": truth_fit,
            }
        )
    return {"repeat_fitness": repeat, "passes": rows}


def _share(runs: dict, key: str, among: dict | None = None, value: bool = True) -> float:
    """Share of the runs (those ``among`` marks ``value``) with a pass whose ``key`` is misfit."""
    hits = [
        any(p[key] == "misfit" for p in v["passes"])
        for k, v in runs.items()
        if among is None or among[k] == value
    ]
    return float(np.mean(hits)) if hits else float("nan")


def summarise(scores: dict) -> dict:
    """Per family: runs with a misfit, plain and checked, and by the declared truth's fit.

    ``where_truth_short``: the runs whose declared truth fits the trials worse than the
    target repeats itself (a difference shows beyond the noise), and the others.
    """
    out = {}
    for family in ("sparse", "undeclared"):
        runs = {k: v for k, v in scores.items() if Path(k).name.startswith(family)}
        if not runs:
            continue
        shown = {
            k: any(p["truth_fitness"] < v["repeat_fitness"] - STATUS_TOLERANCE for p in v["passes"])
            for k, v in runs.items()
        }
        out[family] = {
            "runs": len(runs),
            "truth_short_of_repeat": int(sum(shown.values())),
            "runs_with_misfit_plain": _share(runs, "plain_status"),
            "runs_with_misfit_checked": _share(runs, "status"),
            "checked_where_truth_short": _share(runs, "status", shown),
            "checked_where_truth_fits": _share(runs, "status", shown, False),
            "runs_with_unconverged": float(
                np.mean(
                    [any(p["status"] == "unconverged" for p in v["passes"]) for v in runs.values()]
                )
            ),
        }
    return out


def main() -> None:
    """Score every run given, print and write the summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True, help="JSON: the summary and every run's passes")
    parser.add_argument("--level", choices=tuple(LEVELS), default="realistic")
    parser.add_argument("--passes", type=int, default=3)
    args = parser.parse_args()
    path = Path(args.out)
    doc = json.loads(path.read_text()) if path.exists() else {"runs": {}}
    for run in args.runs:
        if run in doc["runs"]:
            continue
        doc["runs"][run] = score(Path(run), LEVELS[args.level], args.passes)
        statuses = " ".join(
            f"{p['plain_status']}>{p['status']}" for p in doc["runs"][run]["passes"]
        )
        print(f"{run}: repeat {doc['runs'][run]['repeat_fitness']:.4f}  {statuses}", flush=True)
        doc["summary"] = summarise(doc["runs"])
        doc["level"] = args.level
        atomic_write(path, (json.dumps(doc, indent=1) + "\n").encode())  # kill-safe
    print(json.dumps(summarise(doc["runs"]), indent=1))


if __name__ == "__main__":
    main()
