"""The report's main comparison: the best target distance against target trials spent.

After n target trials the EEA has its champion after n passes (passes.csv
``best_target_distance``), and each best-of-N baseline the farthest of its first n
controllers (`eea.study.baselines.best_so_far`): domain randomisation, no estimation and
the oracle (explorations in the hidden truth). Evolution on the target has its own curve.
The claims table says, for each n, whether the EEA is ahead of each (Welch test over
runs, p < 0.05 with a larger mean).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from eea.outputs.markdown import p_value, pm, table
from eea.study.baselines import best_so_far
from eea.study.replication import Replication
from eea.study.stats import mean_sd, welch

BEST_OF = {
    "domain_randomisation": "domain randomisation",
    "no_estimation": "no estimation",
    "oracle": "oracle (exploration in the truth)",
}
"""Best-of-N baselines (the key in baselines.json, its label)."""

ALPHA = 0.05


def curves(rep: Replication) -> dict[str, np.ndarray]:
    """Per method, (runs, n) the best target distance after 1..n trials (NaN: not run).

    ``n`` is the EEA's number of passes; a baseline with fewer trials is NaN past them.
    """
    assert rep.champion is not None
    n = rep.champion.shape[1]
    out = {"EEA": rep.champion}
    have = [b for b in rep.baselines if b]
    for name in BEST_OF:
        if len(have) == len(rep.baselines) and all(name in b for b in have):
            out[name] = np.array([best_so_far(b[name]["target_distances"], n) for b in have])
    return out


def figure(rep: Replication, lines: dict[str, np.ndarray], path: Path) -> None:
    """Mean and 1 SD band of each method's best target distance, against trials."""
    fig = Figure(figsize=(9, 5))
    ax = fig.subplots()
    for k, (name, d) in enumerate(lines.items()):
        x = np.arange(1, d.shape[1] + 1)
        ok = ~np.isnan(d).any(axis=0)
        m, sd = mean_sd(d[:, ok])
        label = "EEA: the champion" if name == "EEA" else f"{BEST_OF[name]}: best of n"
        ax.plot(x[ok], m, marker="o", ms=3, color=f"C{k}", label=f"{label} (mean, 1 SD)")
        if d.shape[0] > 1:
            ax.fill_between(x[ok], m - sd, m + sd, color=f"C{k}", alpha=0.15)
    for i, b in enumerate(x for x in rep.baselines if x and "target_evolution" in x):
        curve = [(t, v) for t, v in b["target_evolution"]["curve"] if t <= rep.champion.shape[1]]
        if curve:
            t, v = zip(*curve)
            ax.plot(t, v, color="grey", lw=0.8, alpha=0.5,
                    label="evolution on the target (per run)" if i == 0 else None)  # fmt: skip
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("target trials spent")
    ax.set_ylabel("best target distance so far (m)")
    ax.set_title("The best controller found against target trials, at equal trials")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def section(rep: Replication, path: Path) -> list[str]:
    """The report's section (Markdown lines); ``equal_trials.png`` written to ``path``."""
    lines = curves(rep)
    if len(lines) == 1:
        return []
    figure(rep, lines, path / "equal_trials.png")
    eea = lines["EEA"]
    head = ["target trials", "EEA champion"]
    head += [f"{BEST_OF[name]} (p; EEA ahead?)" for name in lines if name != "EEA"]
    rows = []
    for n in range(eea.shape[1]):
        row = [str(n + 1), pm(eea[:, n])]
        for name, d in lines.items():
            if name == "EEA":
                continue
            if np.isnan(d[:, n]).any():
                row.append("-")
                continue
            _, p = welch(eea[:, n], d[:, n])
            ahead = p < ALPHA and eea[:, n].mean() > d[:, n].mean()
            behind = p < ALPHA and eea[:, n].mean() < d[:, n].mean()
            verdict = "yes" if ahead else ("behind" if behind else "no difference")
            row.append(f"{pm(d[:, n])} ({p_value(p)}; {verdict})")
        rows.append(row)
    return [
        "## At equal target trials",
        "",
        "The farthest any controller walked on the target after n trials: the EEA's champion "
        "after n passes against the best of the first n controllers of each best-of-N "
        f"baseline (mean ± SD over {eea.shape[0]} runs; Welch test, 'yes' where the EEA is "
        f"ahead at p < {ALPHA}).",
        "",
        table(head, rows),
        "",
        "![At equal target trials](equal_trials.png)",
        "",
    ]
