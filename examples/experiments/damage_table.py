"""The damage runs against their baselines at equal trials after the change, per damage kind.

From `damage_check.py`'s results (runs without the check in a folder ``runs``, with the
check and exploring in the diagnosed damage in ``recover``) and `damage_baselines.py`'s
(the damaged oracle's and domain randomisation's walks, the EEA from scratch's champion
after each pass), for n trials after the change: the mean champion's walk on the damaged
robot of each method, the EEA's share of the damaged oracle's best of the baselines'
trials (7), how many runs are at 0.8 of it or more, and how many are ahead of every
baseline (the intact champion kept, domain randomisation's best of n and the EEA from
scratch after n, where it exists: a stuck sensor has none). The intact champion kept is
read off the run without the check, which has 2 trials after the change: from 3 on, its
champion after 2; where there is no such run, it is the run's own champion from before
the change, tried on the damaged robot. A target whose baselines were not measured is
left out.

    python examples/experiments/damage_table.py --check check.json --baselines baselines.json

``--folder`` names the folder of the runs with the check in ``--check``'s keys (default
``recover``; the Go1-sized robot's are ``go1``).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

AFTER = (1, 2, 3, 5, 7)
"""The numbers of trials after the change the table is read at."""


def _best(walks: list[float], n: int) -> float:
    """The best of the first n walks (a fall: NaN, counted as 0)."""
    return max([w for w in walks[:n] if w == w] or [0.0])


def _champion(run: dict, n: int) -> float:
    """The run's champion on the damaged robot once n trials after the change are spent."""
    done = [p for p in run["passes"] if p["after_change"] >= n]
    if not done:  # a run that ends earlier: its last pass
        done = run["passes"][-1:]
    walk = done[0]["champion_damaged_walk"]
    return walk if walk == walk else 0.0


def main() -> None:
    """Print one table per damage kind and one over all of them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", required=True)
    parser.add_argument("--baselines", required=True)
    parser.add_argument("--folder", default="recover")
    args = parser.parse_args()
    check = json.loads(Path(args.check).read_text())
    base = json.loads(Path(args.baselines).read_text())
    rows: dict[str, list[dict[str, list[float]]]] = defaultdict(list)
    for key, run in sorted(check.items()):
        folder, name = key.split("/")
        if folder != args.folder:
            continue
        target = name.rsplit("_s", 1)[0]
        kept = check.get(f"runs/{name}")
        if target not in base:  # its baselines not measured: left out
            continue
        b = base[target]
        scratch = b.get("from_scratch")
        before = [p["champion_damaged_walk"] for p in run["passes"] if p["after_change"] == 0]
        held = before[-1] if before and before[-1] == before[-1] else 0.0
        row = {
            "EEA": [_champion(run, n) for n in AFTER],
            "intact champion kept": [_champion(kept, min(n, 2)) if kept else held for n in AFTER],
            "domain randomisation": [_best(b["domain_randomisation"], n) for n in AFTER],
            "EEA from scratch": [
                scratch[min(n, len(scratch)) - 1] if scratch else np.nan for n in AFTER
            ],
            "oracle": [_best(b["oracle"], n) for n in AFTER],
            "oracle best of 7": [_best(b["oracle"], 7)] * len(AFTER),
        }
        for kind in (name.split("_")[0], "all"):
            rows[kind].append(row)
    for kind, group in rows.items():
        print(f"\n{kind} ({len(group)} runs), n trials after the change: {AFTER}")
        for method in (
            "EEA",
            "intact champion kept",
            "domain randomisation",
            "EEA from scratch",
            "oracle",
        ):
            means = np.nanmean([r[method] for r in group], axis=0)
            print(f"  {method}: " + " / ".join(f"{m:.2f}" for m in means))
        share = np.array([np.array(r["EEA"]) / r["oracle best of 7"][0] for r in group])
        print(
            "  EEA / the oracle's best of 7: " + " / ".join(f"{m:.2f}" for m in share.mean(axis=0))
        )
        print(
            "  runs at 0.8 of it or more: "
            + " / ".join(str(int(c)) for c in (share >= 0.8).sum(axis=0))
        )
        ahead = []
        for k in range(len(AFTER)):
            count = 0
            for r in group:
                others = [
                    r[m][k]
                    for m in ("intact champion kept", "domain randomisation", "EEA from scratch")
                ]
                count += all(r["EEA"][k] > o for o in others if o == o)
            ahead.append(str(count))
        print("  runs ahead of every baseline: " + " / ".join(ahead))


if __name__ == "__main__":
    main()
