"""The misfit check measured: a failed search told from a wrong model, on targets drawn at random.

Two families drawn with the same seed, so that target k of one is target k of the other
but for what nobody declared: ``sparse`` (1-3 declared unknowns changed, the rest at the
model's values: the model can reproduce every trial exactly, so a ``misfit`` is a false
alarm) and ``undeclared`` (the same declared truth with 1-2 differences no unknown names
on top, `eea.study.undeclared`). Each target is run against with ``[estimation]
misfit_check = "restarts"`` (an ordinary run directory, resumable); then, pass by pass,
the run's status and the declared truth's fitness on the same trials: where that truth
fits the trials worse than 1 - 1e-3, the undeclared difference shows in what the
estimation compares ("visible"), and a ``misfit`` is what the check should say.

    python examples/experiments/misfit_check.py --out runs/misfit --targets 10 --seeds 1
        --summary docs/results/measurements/misfit/summary.json (one line)

With ``--find-missing library`` the runs also look for what is missing
(`eea.cycle.additions`), and the summary says how often the difference added is the
target's: the right kind and entity, the value within 10% of the library's range.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.additions import library, parse
from eea.cycle.estimation import STATUS_TOLERANCE
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.store import atomic_write, read_passes, trials_through
from eea.runs.targets import read_truth
from eea.study.families import FAMILIES
from eea.study.random_targets import record_run

BENCH = "docs/results/measurements/equal_trials/bench.toml"
FAMILY_NAMES = ("sparse", "undeclared")
BY_TRIAL = 3
"""The issue's goal: a wrong model recognised by this trial."""


def _job(args: tuple) -> tuple[str, dict]:
    """Worker: record one run (or find it done) and score its passes."""
    out, config_path, family, spec, seed, passes, optimizer, missing = args
    base = load_config(config_path)
    config = base.replace("run", seed=seed, passes=passes, threads=1)
    config = config.replace(
        "estimation", misfit_check="restarts", optimizer=optimizer, find_missing=missing
    )
    engine = make_engine(config.run.engine, 1)
    problem = Problem.build(config)
    run = record_run(Path(out) / family / f"{spec.name}_s{seed}", problem, spec, engine)
    found = score(run, problem, engine)
    found["changes"] = [[c.kind, c.name, c.value[0]] for c in spec.changes]
    return f"{family}/{spec.name}/s{seed}", found


def score(run: Path, problem: Problem, engine) -> dict:
    """Each pass's status, fits and the declared truth's fit on the same trials."""
    space = problem.space
    true = read_truth(run).truth(problem.robot, space)
    truth = space.encode(true)
    rows = read_passes(run)
    ledger = Ledger(run)
    passes = []
    for row in rows:
        q = int(row["pass"])
        trials = [ledger.read(i)[0] for i in range(1, trials_through(run, q) + 1)]
        estimate = np.array([row[n] for n in space.names])
        truth_fit = float(estimation_fitness(problem, engine, trials)(truth)[0][0])
        searches = [float(v) for v in str(row["misfit_searches"]).split()]
        passes.append(
            {
                "pass": q,
                "status": row["estimate_status"],
                "fitness": float(row["estimation_fitness"]),
                "searches": searches,
                "truth_fitness": truth_fit,
                "target_distance": float(row["target_distance"]),
                "predicted_distance": float(row["predicted_distance"]),
                "added": str(row.get("added") or ""),
                "mean_mass_error": float(np.mean(np.abs(estimate - true)[space.is_mass])),
            }
        )
    return {"passes": passes}


def _share(runs: list, visible: list, test, among=None) -> float:
    chosen = [r for r, v in zip(runs, visible) if among is None or v == among]
    return float(np.mean([test(r) for r in chosen])) if chosen else float("nan")


def _misfit_by(run: list, n: int = BY_TRIAL) -> bool:
    return any(p["status"] == "misfit" for p in run if p["pass"] <= n)


def added_right(changes: list, added: str, problem: Problem) -> tuple[list[bool], list[bool]]:
    """Which differences in the library were added right, and which additions are right.

    Right: the same kind and entity, the value within 10% of the library's range.

    Returns:
        (per difference of the target that the library holds: found right; per addition
        made: it is one of the target's differences, right).
    """
    spans = {(k, n): (v.min(), v.max()) for k, n, v in library(problem.robot)}
    found = {(c.kind, c.name): c.value[0] for c in parse(added)}
    truth = {(kind, name): value for kind, name, value in changes}

    def right(key: tuple[str, str], value: float | None, other: float | None) -> bool:
        if key not in spans or value is None or other is None:
            return False
        low, high = spans[key]
        return abs(value - other) <= 0.1 * (high - low)

    hits = [right(key, value, found.get(key)) for key, value in truth.items() if key in spans]
    made = [right(key, value, truth.get(key)) for key, value in found.items()]
    return hits, made


def summarise(scores: dict, problem: Problem) -> dict:
    """The rates per family: false alarms, wrong models recognised, searches failed."""
    out = {}
    for family in FAMILY_NAMES:
        keys = [k for k in scores if k.startswith(family + "/")]
        runs = [scores[k]["passes"] for k in keys]
        if not runs:
            continue
        visible = [any(p["truth_fitness"] < 1 - STATUS_TOLERANCE for p in r) for r in runs]
        rights = [
            added_right(scores[k].get("changes", []), scores[k]["passes"][-1]["added"], problem)
            for k in keys
        ]
        in_library = [h for h, _ in rights if h]
        made = [m for _, ms in rights for m in ms]
        out[family] = {
            "runs": len(runs),
            "visible": int(sum(visible)),
            "runs_with_misfit": _share(
                runs, visible, lambda r: any(p["status"] == "misfit" for p in r)
            ),
            "runs_with_unconverged": _share(
                runs, visible, lambda r: any(p["status"] == "unconverged" for p in r)
            ),
            "passes_checked": float(np.mean([bool(p["searches"]) for r in runs for p in r])),
            "misfit_by_trial_3_visible": _share(runs, visible, _misfit_by, True),
            "misfit_by_trial_3_invisible": _share(runs, visible, _misfit_by, False),
            "last_pass_misfit_visible": _share(
                runs, visible, lambda r: r[-1]["status"] == "misfit", True
            ),
            "passes_short_of_truth": float(
                np.mean(
                    [p["fitness"] < p["truth_fitness"] - STATUS_TOLERANCE for r in runs for p in r]
                )
            ),
            "mean_mass_error_last": float(np.median([r[-1]["mean_mass_error"] for r in runs])),
            "champion_mean": float(np.mean([max(p["target_distance"] for p in r) for r in runs])),
            "runs_adding_anything": float(np.mean([bool(r[-1]["added"]) for r in runs])),
            "targets_in_library": len(in_library),
            "differences_found": float(np.mean([h for r in in_library for h in r]))
            if in_library
            else float("nan"),
            "targets_with_one_found": float(np.mean([any(r) for r in in_library]))
            if in_library
            else float("nan"),
            "additions": len(made),
            "additions_right": float(np.mean(made)) if made else float("nan"),
        }
    return out


def table(summary: dict) -> str:
    """The summary as a Markdown table."""
    lines = [
        "| family | runs | visible | runs with a misfit | runs with unconverged "
        "| misfit by trial 3 (visible / not) | misfit in the last pass (visible) "
        "| passes checked | passes short of the declared truth | median mass error at the end (kg) "
        "| runs adding | differences found (targets with one found; targets in the library) "
        "| additions right (of) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for family, s in summary.items():
        lines.append(
            f"| {family} | {s['runs']} | {s['visible']} | {s['runs_with_misfit']:.0%} "
            f"| {s['runs_with_unconverged']:.0%} | {s['misfit_by_trial_3_visible']:.0%} / "
            f"{s['misfit_by_trial_3_invisible']:.0%} | {s['last_pass_misfit_visible']:.0%} "
            f"| {s['passes_checked']:.0%} | {s['passes_short_of_truth']:.0%} "
            f"| {s['mean_mass_error_last']:.3f} | {s['runs_adding_anything']:.0%} "
            f"| {s['differences_found']:.0%} ({s['targets_with_one_found']:.0%}; "
            f"{s['targets_in_library']}) | {s['additions_right']:.0%} ({s['additions']}) |"
        )
    return "\n".join(lines)


def main() -> None:
    """Record what is missing, score it, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", default=BENCH)
    parser.add_argument("--targets", type=int, default=10)
    parser.add_argument("--target-seed", type=int, default=2026)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--optimizer", default="multistart")
    parser.add_argument("--find-missing", default="off", choices=("off", "library"))
    parser.add_argument("--families", nargs="+", default=list(FAMILY_NAMES), choices=FAMILY_NAMES)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--summary", help="JSON: the rates, and every run's passes")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "scores.json"
    scores = json.loads(path.read_text()) if path.exists() else {}
    problem = Problem.build(load_config(args.config))
    drawn = {f: FAMILIES[f](problem, args.targets, args.target_seed) for f in args.families}
    jobs = [  # target k of both families together
        (
            str(out),
            args.config,
            family,
            drawn[family][k],
            seed,
            args.passes,
            args.optimizer,
            args.find_missing,
        )
        for k in range(args.targets)
        for seed in args.seeds
        for family in args.families
        if f"{family}/{drawn[family][k].name}/s{seed}" not in scores
    ]
    if jobs:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for key, found in pool.map(_job, jobs):
                scores[key] = found
                atomic_write(path, json.dumps(scores, indent=1).encode())
                statuses = " ".join(p["status"] for p in found["passes"])
                print(f"{key}: {statuses}", flush=True)
    summary = summarise(scores, problem)
    print(table(summary))
    if args.summary:
        doc = {
            "summary": summary,
            "runs": scores,
            "optimizer": args.optimizer,
            "find_missing": args.find_missing,
        }
        Path(args.summary).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
