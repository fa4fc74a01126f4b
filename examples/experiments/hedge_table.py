"""§11's tables: EEA variants against the better alternative, pair by pair, from kept runs.

Reads kept benchmark runs (`equal_trials.py --keep DIR`, `equal_trials_variant.py --keep
DIR`: passes.csv and baselines.json of each NAME_sSEED) and prints, for each variant, its
champion after n trials against the best of n of domain randomisation and of no
estimation and against the oracle's, over the pairs every variant has: the mean, the pairs
at or ahead of the better alternative, the mean share of the oracle; then each pair's row
after the last n, with where the hedge explored (passes.csv ``explored_from``) and where
its champion came from. Runs nothing.

    python examples/experiments/hedge_table.py --runs NAME=DIR [NAME=DIR ...] \
        [--trials 3 5 8] [--summary FILE.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eea.runs.store import atomic_write, read_passes
from eea.study.baselines import best_so_far

ALTERNATIVES = ("domain_randomisation", "no_estimation")


def champions(run: Path, n: int) -> np.ndarray:
    """(n,) the run's champion after 1..n trials (NaN past its passes)."""
    rows = read_passes(run)[:n]
    out = np.full(n, np.nan)
    out[: len(rows)] = [r["best_target_distance"] for r in rows]
    return out


def sources(run: Path) -> str:
    """Where each pass explored (``e``, ``r``, ``m``), and the champion's source."""
    rows = read_passes(run)
    if not rows or "explored_from" not in rows[0]:
        return ""
    letters = "".join(str(r["explored_from"])[0] for r in rows)
    best = int(rows[-1]["best_pass"])
    return f"{letters} (champion: {rows[best - 1]['explored_from']})" if best else letters


def main() -> None:
    """Print the tables (and write them as JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", required=True, help="NAME=DIR, the first the base")
    parser.add_argument("--trials", type=int, nargs="+", default=[3, 5, 8])
    parser.add_argument("--summary")
    args = parser.parse_args()
    variants = dict(v.split("=", 1) for v in args.runs)
    dirs = {k: Path(v) for k, v in variants.items()}
    names = sorted(
        set.intersection(*({p.name for p in d.iterdir() if p.is_dir()} for d in dirs.values()))
    )
    n = max(args.trials)
    base = next(iter(dirs.values()))
    alt, oracle = [], []
    for name in names:
        found = json.loads((base / name / "baselines.json").read_text())
        alt.append(np.fmax(*(best_so_far(found[m]["target_distances"], n) for m in ALTERNATIVES)))
        oracle.append(best_so_far(found["oracle"]["target_distances"], n))
    alt_a, oracle_a = np.array(alt), np.array(oracle)
    curves = {k: np.array([champions(d / name, n) for name in names]) for k, d in dirs.items()}
    doc: dict = {"pairs": names, "trials": {}}
    print(f"{len(names)} pairs")
    print("| trials | " + " | ".join(f"{k}: mean, at or ahead of the better alternative, "
                                        "of the oracle" for k in dirs) +
          " | the better alternative | oracle |")  # fmt: skip
    print("|---" * (len(dirs) + 3) + "|")
    for t in args.trials:
        i = t - 1
        cells, cell = [], {}
        for k, c in curves.items():
            ahead = float(np.mean(c[:, i] >= alt_a[:, i]))
            share = float(np.mean(c[:, i] / oracle_a[:, i]))
            cell[k] = {"mean": float(c[:, i].mean()), "at_least_alternative": ahead,
                       "of_oracle": share}  # fmt: skip
            cells.append(f"{c[:, i].mean():.2f} m, {ahead:.0%}, {share:.2f}")
        cell["alternative"], cell["oracle"] = (
            float(alt_a[:, i].mean()),
            float(oracle_a[:, i].mean()),
        )
        doc["trials"][t] = cell
        print(f"| {t} | " + " | ".join(cells) + f" | {cell['alternative']:.2f} m | "
              f"{cell['oracle']:.2f} m |")  # fmt: skip
    print(f"\nafter {n} trials, pair by pair (m):")
    print("| pair | " + " | ".join(dirs) + " | better alternative | oracle | hedge's sources |")
    print("|---" * (len(dirs) + 4) + "|")
    rows = []
    for j, name in enumerate(names):
        where = [sources(d / name) for d in dirs.values()]
        shown = "; ".join(f"{k}: {w}" for k, w in zip(dirs, where) if w)
        values = [float(curves[k][j, n - 1]) for k in dirs]
        rows.append({"pair": name, **dict(zip(dirs, values)), "sources": shown})
        print(f"| {name} | " + " | ".join(f"{v:.2f}" for v in values) +
              f" | {alt_a[j, n - 1]:.2f} | {oracle_a[j, n - 1]:.2f} | {shown} |")  # fmt: skip
    doc["by_pair"] = rows
    if args.summary:
        atomic_write(Path(args.summary), (json.dumps(doc, indent=1) + "\n").encode())


if __name__ == "__main__":
    main()
