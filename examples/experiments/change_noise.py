"""Can one retest tell a changed robot from a noisy one? The change check's margin, calibrated.

For each damage run given (a target with one ``[[target.events]]`` change) and each of its
first four controllers: the target made noisy (`eea.study.noisy_targets`, the realistic
and high levels, two noise seeds), the controller tried on it four times before the change
(trials 1-4) and once after it (trial 5). The unchanged sequence gives three retest scores
(`eea.cycle.change.change_score` of each trial against the one before); the check, seeing
them in order, calls the 3rd or 4th a change where it exceeds the margin times the
largest before it (a false change); the changed trial is found where it exceeds the margin
times the largest of the three. Printed for margins 1.5, 2 and 3; the walks likewise (a
change where the walk leaves the earlier walks' mean by more than the margin times their
range, plus 5 cm).

    python examples/experiments/change_noise.py --out FILE.json RUN ...
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from eea.cycle.change import change_score
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.pinned import run_robot
from eea.runs.runner import read_run
from eea.runs.targets import SimulatedTarget, read_truth
from eea.study.noisy_targets import noise_at

LEVELS = (1.0, 3.0)
SEEDS = (7, 8)
MARGINS = (1.5, 2.0, 3.0)


def _at(target: SimulatedTarget, controller: np.ndarray, trial: int, steps: int):
    """The target's trial number ``trial`` of a controller (its noise and events)."""
    target.trials = trial - 1
    return target.trial(controller, steps)


def sequences(run: Path) -> list[dict]:
    """The retest scores and walks of a run's first four controllers on its noisy target."""
    config, _, _ = read_run(run)
    robot, spec, ledger = run_robot(run, config), read_truth(run), Ledger(run)
    engine, steps = make_engine("auto", 1), config.exploration.steps
    out = []
    for level in LEVELS:
        for seed in SEEDS:
            target = SimulatedTarget(
                robot, dataclasses.replace(spec, noise=noise_at(level, seed)), engine
            )
            for k in range(1, 5):
                controller = ledger.read(k)[0].controller

                intact, changed = (
                    [_at(target, controller, i, steps) for i in range(1, 5)],
                    _at(target, controller, 5, steps),
                )
                out.append(
                    {
                        "run": run.name,
                        "level": level,
                        "seed": seed,
                        "controller": k,
                        "same": [change_score(intact[i - 1], intact[i]) for i in range(1, 4)],
                        "changed": change_score(intact[-1], changed),
                        "walks": [r.distance for r in intact],
                        "changed_walk": changed.distance,
                    }
                )
    return out


def main() -> None:
    """Measure, then print the false and true change rates per level and margin."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    rows = [r for run in map(Path, args.runs) for r in sequences(run)]
    Path(args.out).write_text(json.dumps(rows, indent=1))
    for level in LEVELS:
        r = [x for x in rows if x["level"] == level]
        for m in MARGINS:
            false = np.mean(
                [s[1] > m * s[0] or s[2] > m * max(s[:2]) for s in (x["same"] for x in r)]
            )
            found = np.mean([x["changed"] > m * max(x["same"]) for x in r])

            def moved(walks: list[float], new: float, m: float = m) -> bool:
                return abs(new - np.mean(walks)) > m * np.ptp(walks) + 0.05

            wfalse = np.mean(
                [
                    moved(x["walks"][:2], x["walks"][2]) or moved(x["walks"][:3], x["walks"][3])
                    for x in r
                ]
            )
            wfound = np.mean([moved(x["walks"], x["changed_walk"]) for x in r])
            print(
                f"level {level:g} margin {m:g} ({len(r)} sequences): series false {false:.0%}, "
                f"found {found:.0%}; walk false {wfalse:.0%}, found {wfound:.0%}"
            )


if __name__ == "__main__":
    main()
