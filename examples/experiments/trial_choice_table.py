"""Mass and lag errors after given trials for replications that differ in trial choice.

They may differ in the estimation's optimizer too; each row names both.

    python examples/experiments/trial_choice_table.py runs/paper runs/disagreement \
        runs/best_informative [--after 3 5 20] [--runs 3]

Each replication's runs are read with `eea.study.replication.load_replication` (their hidden
truth from truth.toml); the first ``--runs`` runs of each (the same seeds) are compared.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from eea.study.replication import load_replication


def main() -> None:
    """Print one table row per replication."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("replications", nargs="+")
    parser.add_argument("--after", type=int, nargs="+", default=[3, 5, 20])
    parser.add_argument("--runs", type=int, default=None)
    args = parser.parse_args()
    print(
        "| trial choice | optimizer | runs | "
        + " | ".join(f"mass error after {a} (kg) | lags exact after {a}" for a in args.after)
        + " | target distance at the last (m) |"
    )
    print("|---|---|---|" + "---|---|" * len(args.after) + "---|")
    for path in args.replications:
        rep = load_replication(Path(path))
        n = args.runs or len(rep.dirs)
        inc, lags = rep.increases[:n], rep.lags[:n]
        assert rep.true_increases is not None and rep.true_lags is not None
        cells = []
        for a in args.after:
            err = np.abs(inc[:, a - 1] - rep.true_increases).mean(axis=1)
            exact = (lags[:, a - 1] == rep.true_lags).mean()
            sd = err.std(ddof=1) if len(err) > 1 else 0.0
            cells += [f"{err.mean():.3f} ± {sd:.3f}", f"{exact:.0%}"]
        target = rep.target[:n, -1]
        choice, optimizer = rep.config.exploration.trial_choice, rep.config.estimation.optimizer
        row = f"| {choice} | {optimizer} | {n} | " + " | ".join(cells)
        print(row + f" | {target.mean():.2f} |")


if __name__ == "__main__":
    main()
