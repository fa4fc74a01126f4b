"""Damage runs with and without the change check: when the change is found, what it costs.

For each finished run of a target whose truth.toml schedules a ``[[target.events]]``
change: the passes whose change check fired (passes.csv ``change_detected``, runs with
``[trial] change_check = "retest"``), whether the first of them is the pass of the first
trial after the change, any detection before it (false), and after every pass the
*champion on the damaged robot*: the walk of the controller the run reports as its
champion, tried on the target as it is after the change (a measurement trial the run never
sees; a fall walks 0), against the target trials spent after the change. A run without the
check keeps the intact robot's champion; with it, the champion is chosen among the trials
after the change.

    python examples/experiments/damage_check.py --out FILE.json RUN ...
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from eea.cycle.diagnosis import GAIN_RANGE, LIBRARY_RANGES, state_diagnosis
from eea.cycle.problem import Problem
from eea.cycle.state import CycleState
from eea.rollout import make_engine
from eea.runs.checkpoint import change_state
from eea.runs.ledger import Ledger
from eea.runs.pinned import run_robot
from eea.runs.runner import read_run
from eea.runs.store import load_pass, read_passes
from eea.runs.targets import SimulatedTarget, read_truth

AFTER = 10**6
"""The trial number a measurement trial gets: past the run's, so every event has happened."""


def diagnoses(run: Path, rows: list[dict]) -> dict[int, str]:
    """Each pass's diagnosis text from the first detection on (pass -> text)."""
    found = [int(r["pass"]) for r in rows if r.get("change_detected")]
    if not found:
        return {}
    if "change_diagnosis" in rows[0]:
        return {int(r["pass"]): r["change_diagnosis"] for r in rows if int(r["pass"]) >= found[0]}
    config, _, _ = read_run(run)
    problem = Problem.build(config, run_robot(run, config))
    ledger, engine = Ledger(run), make_engine("auto", 1)
    trials = tuple(ledger.read(i)[0] for i in range(1, ledger.count() + 1))
    out = {}
    for q in range(found[0], len(rows) + 1):  # the state the cycle had after pass q
        done = trials[: int(rows[q - 1]["target_trials"])]
        state = CycleState(recordings=done, **change_state(run, rows[:q]))
        out[q] = state_diagnosis(problem, engine, state).text()
    return out


def graded(text: str, event) -> tuple[bool, bool]:
    """Whether a diagnosis names the event's kind and part, and its value within 10%."""
    kind, name, value = text.split()[:3]
    right = kind == event.kind and name == event.name
    ranges = {"sensor_stuck": (0.0, 1.0), **LIBRARY_RANGES}
    low, high = ranges.get(kind, GAIN_RANGE)
    width = high - low
    return right, right and abs(float(value) - event.value) <= 0.1 * width


def check(run: Path) -> dict:
    """One run's detections and its champion's walk on the damaged robot after each pass."""
    config, _, _ = read_run(run)
    spec = read_truth(run)
    after = min(e.after for e in spec.events)
    target = SimulatedTarget(run_robot(run, config), spec, make_engine("auto", 1))
    rows = read_passes(run)
    passes = []
    for row in rows:
        best = int(row["best_pass"])
        walk = math.nan
        if best:
            target.trials = AFTER
            steps = config.exploration.steps  # the trials' own length
            trial = target.trial(np.asarray(load_pass(run, best)["controller"]), steps)
            walk = 0.0 if trial.fell >= 0 else trial.distance
        passes.append(
            {
                "pass": int(row["pass"]),
                "trials": int(row["target_trials"]),
                "after_change": max(0, int(row["target_trials"]) - after),
                "detected": bool(row.get("change_detected", 0)),
                "champion_damaged_walk": walk,
                "best_target_distance": row["best_target_distance"],
            }
        )
    first_changed = next(p["pass"] for p in passes if p["trials"] > after)
    found = [p["pass"] for p in passes if p["detected"]]
    event = min(spec.events, key=lambda e: e.after)
    named = diagnoses(run, rows)
    return {
        "event": [event.kind, event.name, event.value],
        "diagnoses": {str(q): [t, *graded(t, event)] for q, t in named.items()},
        "after_trial": after,
        "first_changed_pass": first_changed,
        "detected": found,
        "in_time": bool(found) and found[0] == first_changed,
        "false": [q for q in found if q < first_changed],
        "passes": passes,
    }


def main() -> None:
    """Measure every run given (resumable: runs in FILE are kept), then print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    path = Path(args.out)
    results = json.loads(path.read_text()) if path.exists() else {}
    for run in map(Path, args.runs):
        key = f"{run.parent.name}/{run.name}"
        if key not in results and (run / "passes.csv").exists():
            results[key] = check(run)
            path.write_text(json.dumps(results, indent=1))
    print(
        "| run | found in pass | in the pass of the first changed trial | false | champion "
        "on the damaged robot after 1, 2, 3, 5, 7 trials after the change (m) |"
    )
    print("|---|---|---|---|---|")
    for key, v in sorted(results.items()):
        walks = []
        for k in (1, 2, 3, 5, 7):
            done = [p for p in v["passes"] if p["after_change"] >= k]
            walks.append(f"{done[0]['champion_damaged_walk']:.2f}" if done else "-")
        print(
            f"| {key} | {v['detected'][:1] or '-'} | {v['in_time']} | {len(v['false'])} | "
            f"{' / '.join(walks)} |"
        )

    print()
    print("| run | what broke, in the pass that found it / the next / the one after | right part |")
    print("|---|---|---|")
    for key, v in sorted(results.items()):
        named = sorted(v["diagnoses"].items(), key=lambda kv: int(kv[0]))[:3]
        if named:
            texts = " / ".join(t.split(" (")[0] for _, (t, *_) in named)
            marks = " / ".join(
                ("value" if ok else "part") if right else "no" for _, (_, right, ok) in named
            )
            print(f"| {key} | {texts} | {marks} |")

    print()
    summarise(results)


def summarise(results: dict) -> None:
    """Per group of runs, then per damage kind: detections, diagnoses, the champion's walks.

    A group is the runs' folder; a kind, the run's name up to its first ``_`` (dead, weak,
    short, stuck, icy).
    """
    groups: dict[str, list[dict]] = {}
    for key, v in sorted(results.items()):
        groups.setdefault(key.split("/")[0], []).append(v)
    for key, v in sorted(results.items()):
        folder, name = key.split("/")
        groups.setdefault(f"{folder}, {name.split('_')[0]}", []).append(v)
    for group, runs in groups.items():
        n = len(runs)
        found = sum(v["in_time"] for v in runs)
        false = sum(bool(v["false"]) for v in runs)
        line = f"{group} ({n} runs): found in the pass of the first changed trial {found}"
        line += f", false {false}"
        named = [sorted(v["diagnoses"].items(), key=lambda kv: int(kv[0])) for v in runs]
        if any(named):
            for k in range(3):
                at = [d[k][1] for d in named if len(d) > k]
                line += f"; pass +{k}: right {sum(a[1] for a in at)}, exact {sum(a[2] for a in at)}"
        walks = []
        for k in (1, 2, 3, 5, 7):
            done = [[p for p in v["passes"] if p["after_change"] >= k] for v in runs]
            if all(done):
                walks.append(f"{k}: {np.mean([d[0]['champion_damaged_walk'] for d in done]):.2f}")
        print(line + "; champion on the damaged robot after n: " + ", ".join(walks))


if __name__ == "__main__":
    main()
