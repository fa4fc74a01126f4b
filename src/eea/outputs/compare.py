"""``eea compare A B --out DIR``: two replications on the same seeds, side by side.

Written for comparing the paper's settings with robust exploration (docs/spec.md §12),
but any two replications of the same target and seeds compare: per pass, each side's
predicted, simulated and target distances, target / predicted, the Welch test between
target and predicted distances and the first pass from which no difference is
significant; the target distance after each number of target trials against the
baselines (from whichever side has them: they never use an ensemble, so one set serves
both), evolution on the target included; wall time; and the goals of the comparison, each
with its tolerance.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from eea.errors import RunDirError
from eea.outputs import plots
from eea.outputs.markdown import p_value as _p
from eea.outputs.markdown import pm as _pm
from eea.outputs.markdown import table as _table
from eea.runs.runner import run_config
from eea.study.one_run import read_timing
from eea.study.replication import Replication, load_replication
from eea.study.stats import first_pass_not_significant, welch, welch_per_pass

RATIO_GOAL = 0.9
"""Mean target / mean predicted distance to reach from pass `PASS_GOAL` on."""
PASS_GOAL = 5
"""The pass by which transfer should be good and stay so."""


def _seeds(rep: Replication) -> list[int]:
    return [run_config(d).run.seed for d in rep.dirs]


def _label(path: Path) -> str:
    meta = path / "replication.json"
    if meta.exists():
        try:
            return str(json.loads(meta.read_text()).get("preset", path.name))
        except (OSError, ValueError):
            pass
    return path.name


def _wall(rep: Replication) -> tuple[float, float]:
    """Summed wall seconds of the runs and of their baselines (one worker each)."""
    times = [read_timing(d) for d in rep.dirs]
    return sum(t.get("eea_s", 0.0) for t in times), sum(t.get("baselines_s", 0.0) for t in times)


def _common(a: Replication, b: Replication) -> tuple[Replication, Replication]:
    """Both sides cut to the runs with the same seed and to the passes both have."""
    seeds_a, seeds_b = _seeds(a), _seeds(b)
    common = [s for s in seeds_a if s in seeds_b]
    if not common:
        raise RunDirError("the two replications share no run seed: nothing to compare")
    passes = min(a.sim.shape[1], b.sim.shape[1])

    def cut(rep: Replication, seeds: list[int]) -> Replication:
        idx = [seeds.index(s) for s in common]
        arrays = {
            k: getattr(rep, k)[idx][:, :passes]
            for k in ("sim", "target", "trials", "increases", "lags", "fitness")
        }
        arrays["predicted"] = rep.predicted[idx][:, :passes]
        arrays["predicted_sd"] = rep.predicted_sd[idx][:, :passes]
        arrays["spreads"] = None if rep.spreads is None else rep.spreads[idx][:, :passes]
        return Replication(
            dirs=[rep.dirs[i] for i in idx],
            true_increases=rep.true_increases,
            true_lags=rep.true_lags,
            baselines=[rep.baselines[i] for i in idx],
            config=rep.config,
            **arrays,
        )

    return cut(a, seeds_a), cut(b, seeds_b)


def _evolution_at(baselines: list[dict | None], passes: int) -> np.ndarray | None:
    curves = [b["target_evolution"]["curve"] for b in baselines if b]
    return plots.curve_at(curves, np.arange(1, passes + 1)) if curves else None


def compare(path_a: Path, path_b: Path, out: Path) -> Path:
    """Write ``out/comparison.md`` and ``out/comparison.png``; return the report's path.

    Raises:
        RunDirError: if either side has nothing to report or they share no seed.
    """
    a, b = _common(load_replication(path_a), load_replication(path_b))
    labels = [_label(path_a), _label(path_b)]
    if labels[0] == labels[1]:
        labels = [path_a.name, path_b.name]
    if labels[0] == labels[1]:
        labels = [str(path_a), str(path_b)]
    out.mkdir(parents=True, exist_ok=True)
    runs, passes = a.sim.shape
    baselines = a.baselines if any(a.baselines) else b.baselines
    evolution = _evolution_at(baselines, passes)
    rows, goals = [], []
    per_side = {}
    for label, rep in zip(labels, (a, b)):
        p = welch_per_pass(rep.predicted, rep.target)
        first = first_pass_not_significant(p)
        ratio = rep.target.mean(axis=0) / rep.predicted.mean(axis=0)
        per_side[label] = (p, first, ratio)
    for i in range(passes):
        row = [str(i + 1)]
        for label, rep in zip(labels, (a, b)):
            p, _, ratio = per_side[label]
            row += [_pm(rep.predicted[:, i]), _pm(rep.target[:, i]), f"{ratio[i]:.2f}", _p(p[i])]
        evo = "n/a" if evolution is None else f"{np.nanmean(evolution[:, i]):.2f}"
        rows.append(row + [evo])
    head = ["pass (trials)"]
    for label in labels:
        head += [
            f"{label}: predicted",
            f"{label}: target",
            f"{label}: target / predicted",
            f"{label}: Welch p",
        ]
    head.append("evolution on the target: best after as many trials")
    for label in labels:
        p, first, ratio = per_side[label]
        late = ratio[PASS_GOAL - 1 :] if passes >= PASS_GOAL else np.array([])
        ok_ratio = late.size > 0 and bool((late >= RATIO_GOAL).all())
        goals.append(
            [
                f"{label}: mean target / predicted >= {RATIO_GOAL} from pass {PASS_GOAL} on",
                "min over those passes: " + (f"{late.min():.2f}" if late.size else "n/a"),
                "yes" if ok_ratio else "no",
            ]
        )
        goals.append(
            [
                f"{label}: no significant difference (Welch p > 0.05) from some pass "
                f"<= {PASS_GOAL} on",
                f"first such pass: {first if first else 'none'}",
                "yes" if first is not None and first <= PASS_GOAL else "no",
            ]
        )
    _, p_final = welch(b.target[:, -1], a.target[:, -1])
    goals.append(
        [
            f"{labels[1]}: final-pass target distance above {labels[0]}'s (pass {passes})",
            f"{_pm(b.target[:, -1])} vs {_pm(a.target[:, -1])} m; Welch p = {_p(p_final)}",
            "yes" if b.target[:, -1].mean() > a.target[:, -1].mean() else "no",
        ]
    )
    if evolution is not None:
        evo_final = float(np.nanmean(evolution[:, -1]))
        goals.append(
            [
                f"{labels[1]}: final-pass target distance above evolution on the target "
                f"after {int(a.trials[0, -1])} trials",
                f"{b.target[:, -1].mean():.2f} vs {evo_final:.2f} m",
                "yes" if b.target[:, -1].mean() > evo_final else "no",
            ]
        )
    walls = []
    for label, rep in zip(labels, (a, b)):
        eea_s, base_s = _wall(rep)
        walls.append(
            [label, f"{eea_s / 60:.1f}", f"{base_s / 60:.1f}", f"{eea_s / max(runs, 1) / 60:.1f}"]
        )
    plots.comparison_figure(
        {label: (rep.predicted, rep.target) for label, rep in zip(labels, (a, b))},
        [bl["target_evolution"]["curve"] for bl in baselines if bl],
        out / "comparison.png",
    )
    text = "\n".join(
        [
            f"# eea comparison: {labels[0]} against {labels[1]}",
            "",
            f"{runs} runs with the same seeds on each side, {passes} passes, from "
            f"`{path_a}` and `{path_b}`. Distances in metres (mean ± 1 SD over runs). "
            "Predicted: the exploration ensemble's mean distance of C_i over a fresh draw "
            "of its members (the simulated distance without an ensemble); Welch's test "
            "compares the predicted and target distances of the same controllers.",
            "",
            "## Goals",
            "",
            _table(["goal", "measured", "reached"], goals),
            "",
            "## Per pass",
            "",
            _table(head, rows),
            "",
            "![Comparison](comparison.png)",
            "",
            "Left: mean target / mean predicted distance per pass. Right: target distance "
            "against target trials spent, with evolution on the target's best so far.",
            "",
            "## Wall time",
            "",
            _table(["side", "runs (worker-min)", "baselines (worker-min)", "per run (min)"], walls),
            "",
        ]
    )
    report = out / "comparison.md"
    report.write_text(text)
    return report
