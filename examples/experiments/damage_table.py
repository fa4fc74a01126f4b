"""The damage runs against their baselines at equal trials after the change, per damage kind.

From `damage_check.py`'s results (runs without the check in a folder ``runs``, with the
check and exploring in the diagnosed damage in ``recover``) and `damage_baselines.py`'s
(the damaged oracle's and domain randomisation's walks, the EEA from scratch's champion
after each pass), for n trials after the change: the mean champion's walk on the damaged
robot of each method, the EEA's share of the damaged oracle's best of the baselines'
trials (7), how many runs are at 0.8 of it or more (and after how many trials the median
run gets there, the issue's goal), and how many are ahead of every
baseline (the intact champion kept, domain randomisation's best of n and the EEA from
scratch after n, where it exists: a stuck sensor has none): strictly, and at least as far
(a tie is the same controller: the intact champion kept is also the EEA's champion until a
later trial beats it); and against each baseline over the runs, the mean difference and the
one-sided Wilcoxon signed-rank test of the paired walks (the EEA farther; ``--summary``
writes these figures to a JSON file). The intact champion kept is
read off the run without the check, which has 2 trials after the change: from 3 on, its
champion after 2; where there is no such run, it is the run's own champion from before
the change, tried on the damaged robot. A target whose baselines were not measured is
left out.

    python examples/experiments/damage_table.py --check check.json --baselines baselines.json \
        [--summary table.json]

``--folder`` names the folder of the runs with the check in ``--check``'s keys (default
``recover``; the Go1-sized robot's are ``go1``).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats

AFTER = (1, 2, 3, 5, 7)
"""The numbers of trials after the change the table is read at."""

BASELINES = ("intact champion kept", "domain randomisation", "EEA from scratch")
"""The methods the EEA is compared with at equal trials after the change."""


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
    parser.add_argument("--summary", help="write the table's figures to this JSON file")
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
        every = [_champion(run, n) for n in range(1, AFTER[-1] + 1)]  # n = 1, 2, ...
        row = {
            "EEA": [every[n - 1] for n in AFTER],
            "EEA every n": every,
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
    summary = {kind: table(kind, group) for kind, group in rows.items()}
    if args.summary:
        Path(args.summary).write_text(json.dumps(summary, indent=1) + "\n")


def table(kind: str, group: list[dict[str, list[float]]]) -> dict:
    """Print one group's table and return its figures (method -> one value per n in AFTER)."""
    print(f"\n{kind} ({len(group)} runs), n trials after the change: {AFTER}")
    out: dict = {"runs": len(group), "after": list(AFTER)}
    for method in ("EEA", *BASELINES, "oracle"):
        values = np.array([r[method] for r in group])
        if np.isnan(values).all():
            continue
        means = np.nanmean(values, axis=0)
        out[method] = [round(float(m), 4) for m in means]
        print(f"  {method}: " + " / ".join(f"{m:.2f}" for m in means))
    share = np.array([np.array(r["EEA"]) / r["oracle best of 7"][0] for r in group])
    out["share of the oracle's best of 7"] = [round(float(m), 4) for m in share.mean(axis=0)]
    out["runs at 0.8 of it"] = [int(c) for c in (share >= 0.8).sum(axis=0)]
    print("  EEA / the oracle's best of 7: " + " / ".join(f"{m:.2f}" for m in share.mean(axis=0)))
    print("  runs at 0.8 of it or more: " + " / ".join(map(str, out["runs at 0.8 of it"])))
    first = [
        next(
            (n for n, w in enumerate(r["EEA every n"], 1) if w >= 0.8 * r["oracle best of 7"][0]),
            np.inf,
        )
        for r in group
    ]
    median = float(np.median(first))
    out["median trials to 0.8 of it"] = median if median < np.inf else None  # not within 7
    print(f"  trials after the change until 0.8 of it, median run: {median:g}")
    for name, beats in (("ahead of", np.greater), ("at least as far as", np.greater_equal)):
        counts = []
        for k in range(len(AFTER)):
            counts.append(
                sum(
                    all(beats(r["EEA"][k], r[m][k]) for m in BASELINES if r[m][k] == r[m][k])
                    for r in group
                )
            )
        out[f"runs {name} every baseline"] = counts
        print(f"  runs {name} every baseline: " + " / ".join(map(str, counts)))
    for m in BASELINES:
        cells, text = [], []
        for k in range(len(AFTER)):
            pairs = [(r["EEA"][k], r[m][k]) for r in group if r[m][k] == r[m][k]]
            if not pairs:  # no run of the group has this baseline (a stuck sensor's scratch)
                break
            diff = np.array([a - b for a, b in pairs])
            p = paired_p(diff)
            cells.append(
                {"runs": len(diff), "mean_difference": round(float(diff.mean()), 4), "p": p}
            )
            text.append(f"{diff.mean():+.2f} (p {p:.3g})")
        if not cells:
            continue
        out[f"EEA minus {m}"] = cells
        print(f"  EEA minus {m}, mean (one-sided Wilcoxon p): " + " / ".join(text))
    return out


def paired_p(diff: np.ndarray) -> float:
    """The one-sided Wilcoxon signed-rank p that the differences are above 0 (ties dropped).

    Args:
        diff: (runs,) the EEA's walk minus the baseline's, per run.

    Returns:
        The p value, 1.0 where every difference is 0.
    """
    if not np.any(diff):
        return 1.0
    return float(stats.wilcoxon(diff, alternative="greater").pvalue)


if __name__ == "__main__":
    main()
