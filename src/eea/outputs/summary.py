"""The few lines ``eea run`` ends with: the gap closing, the estimate, the champion, what next."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from eea.outputs.changes import changes
from eea.outputs.controller_file import champion_pass
from eea.outputs.misfits import misfit_lines
from eea.runs.pinned import run_problem
from eea.runs.runner import read_run
from eea.runs.store import read_passes
from eea.runs.targets import read_truth


def _ratio(row: dict[str, float]) -> str:
    sim, target = row["sim_distance"], row["target_distance"]
    if not math.isfinite(target):
        return f"sim {sim:.2f} m, target not measured"
    share = f"{target / sim:.2f}" if abs(sim) > 1e-9 else "n/a"
    return f"target / sim {share} ({target:.2f} of {sim:.2f} m)"


def run_summary(out: Path) -> list[str]:
    """Lines that say what a finished (or stopped) run reached, and the next commands.

    Returns:
        The lines: the gap at the first and the last pass, the last estimate against the
        truth (a simulated target only: lags exact, mean mass error, the largest error of
        another unknown as a share of its range), the champion and where it goes.
    """
    config, _, _ = read_run(out)
    rows = read_passes(out)
    if not rows:
        return [f"{out}: no pass finished yet"]
    first, last = rows[0], rows[-1]
    lines = [
        f"the gap: pass 1 {_ratio(first)}; pass {int(last['pass'])} {_ratio(last)}",
    ]
    truth = read_truth(out)
    if truth is not None:
        problem = run_problem(out, config)
        space = problem.space
        true = truth.truth(problem.robot, space)
        estimate = np.array([last[n] for n in space.names])
        err = np.abs(estimate - true)
        parts = []
        if space.is_lag.any():
            exact = int((err[space.is_lag] == 0).sum())
            parts.append(f"lags {exact} of {int(space.is_lag.sum())} exact")
        if space.is_mass.any():
            parts.append(f"mean mass error {err[space.is_mass].mean():.3f} kg")
        other = ~space.is_lag & ~space.is_mass
        if other.any():
            span = (space.high - space.low)[other]
            parts.append(f"other unknowns within {(err[other] / span).max():.1%} of their range")
        lines.append(
            f"estimate after pass {int(last['pass'])} against the truth: " + ", ".join(parts)
        )
    p = champion_pass(out)
    best = rows[p - 1]["target_distance"]
    trials = int(last.get("best_target_trials", 1))
    if trials > 1 or last.get("change_detected") is not None:  # its mean, or its walk since
        best = last["best_target_distance"]  # the latest change of the target
    lines += changes(rows)
    lines += misfit_lines(rows, config)
    if math.isfinite(best):
        over = (
            f" (mean of {trials} trials, SD {last['best_target_sd']:.2f} m)" if trials > 1 else ""
        )
        lines.append(
            f"champion: pass {p}'s controller, {best:.2f} m on the target{over}: "
            f"eea export {out} --controller --out {out / 'champion.json'}"
        )
    lines.append(
        f"next: eea report {out} (figures, claims); eea video {out} --side-by-side; "
        f"eea export {out} --out {out / 'estimated.xml'} (the repaired simulator)"
    )
    return lines
