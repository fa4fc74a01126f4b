"""The figure of §9: the champion's walk against target trials, through the damage.

From `damage_check.py`'s results (groups of runs by folder: without the check, with it,
with it and exploring in the diagnosed damage) and `damage_baselines.py`'s: for each
group, after each pass, the mean over its targets of the champion's walk on the robot as
it then is (before the change its walk on the intact target, passes.csv
``best_target_distance``; after it the walk of that controller on the damaged target),
against the target trials spent; and, after the change, the baselines' best of n at n
trials after it (the damaged oracle, domain randomisation, the EEA from scratch).

    python examples/experiments/damage_figure.py --check check.json \
        --baselines baselines.json --out damage.png
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LABELS = {
    "runs": "no change check (the intact champion kept)",
    "retest": "change check",
    "recover": "change check, exploring in the diagnosed damage (0.27)",
    "recovery": "the same, recovering 3 trials without retests (0.30)",
    "seeded": "the same, explorations after the change seeded with the champion (0.31)",
    "go1": "change check, exploring in the diagnosed damage, recovering without retests (0.30)",
    "go1_seeded": "the same, explorations after the change seeded with the champion (0.31)",
}


def curves(check: dict) -> dict[str, dict[int, list[float]]]:
    """Per group, per trial count: the champion's walks on the robot as it then is.

    A run's champion at t trials is the one its last pass within t trials reported (runs
    whose passes spend different numbers of trials, as after a change without retests,
    share every trial count). A controller that fell on the damaged robot walks 0
    (`damage_check.py`), and so does a run with no champion after the change (every trial
    after it fell), as `damage_table.py` counts it; before the change a pass with no
    champion yet (every trial fell) counts nothing.
    """
    out: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for key, run in check.items():
        group = key.split("/")[0]
        passes = run["passes"]
        for t in range(passes[0]["trials"], passes[-1]["trials"] + 1):
            p = [q for q in passes if q["trials"] <= t][-1]
            after = p["trials"] > run["after_trial"]
            walk = p["champion_damaged_walk"] if after else p["best_target_distance"]
            if after and walk != walk:
                walk = 0.0
            if walk == walk:
                out[group][t].append(walk)
    return out


def main() -> None:
    """Draw the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", required=True)
    parser.add_argument("--baselines")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    check = json.loads(Path(args.check).read_text())
    after = next(iter(check.values()))["after_trial"]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    runs = defaultdict(int)
    for key in check:
        runs[key.split("/")[0]] += 1
    for group, by_trials in sorted(curves(check).items()):
        x = sorted(t for t in by_trials if len(by_trials[t]) == runs[group])  # every run there
        ax.step(
            x,
            [np.mean(by_trials[t]) for t in x],
            where="post",
            label=f"{LABELS.get(group, group)} ({runs[group]} runs)",
        )
    if args.baselines:
        base = {
            k: v
            for k, v in json.loads(Path(args.baselines).read_text()).items()
            if not k.startswith("_")
        }
        for method, style in (
            ("oracle", ":"),
            ("domain_randomisation", "--"),
            ("from_scratch", "-."),
        ):
            series = [v[method] for v in base.values() if v.get(method)]
            if not series:
                continue
            n = min(len(s) for s in series)
            if method == "from_scratch":
                best = [np.mean([s[k] for s in series]) for k in range(n)]
            else:
                best = [
                    np.mean([max([w for w in s[: k + 1] if w == w] or [0.0]) for s in series])
                    for k in range(n)
                ]
            label = {
                "oracle": "damaged oracle, best of n",
                "domain_randomisation": "domain randomisation, best of n",
                "from_scratch": "EEA from scratch",
            }[method]
            ax.plot([after + 1 + k for k in range(n)], best, style, color="grey", label=label)
    ax.axvline(after + 0.5, color="k", lw=0.8)
    ax.text(after + 0.6, ax.get_ylim()[1] * 0.95, "damage", va="top")
    ax.set_xlabel("target trials")
    ax.set_ylabel("champion's walk on the robot as it is (m, mean)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
