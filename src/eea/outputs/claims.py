"""The paper's claims (SPEC §10), each with the tolerance inside which it holds."""

from __future__ import annotations

import math

import numpy as np

from eea.outputs.markdown import p_value as _p
from eea.robot.simparams import MASS_NAMES
from eea.study.replication import Replication
from eea.study.stats import (
    first_pass_not_significant,
    lag_recovery,
    mass_error,
    welch,
    welch_per_pass,
)

Claim = tuple[str, str, str, str]
"""(claim, the tolerance within which it holds, what was measured, verdict)."""

PASS1_BAND = (0.35, 0.65)
"""Target / sim at pass 1 for "about 50% less" to hold."""
CLOSE_BY = 6
"""The latest first pass without a significant difference for "from about pass 5" to hold."""


def _verdict(holds: bool, number: str) -> str:
    return "yes" if holds else f"differs ({number})"


def claims(rep: Replication) -> list[Claim]:
    """The paper's claims (SPEC §10), each with its tolerance, the measurement and a verdict.

    A claim holds only inside its stated tolerance; otherwise the verdict reads "differs"
    with the number measured. The claims are about the paper's quadruped: another robot's
    replication gets one row that says so, and none is judged.
    """
    if rep.config.robot.mjcf:
        return [
            (
                "The paper's claims",
                "-",
                "they are about the paper's quadruped (and its Table 1 target); this robot is "
                "another, so none is judged",
                "n/a",
            )
        ]
    runs, passes = rep.sim.shape
    p = welch_per_pass(rep.sim, rep.target)
    first = first_pass_not_significant(p)
    ratio1 = rep.target[:, 0].mean() / rep.sim[:, 0].mean()
    rows = _truth_claims(rep)
    low, high = PASS1_BAND
    significant = math.isnan(p[0]) or p[0] < 0.05
    rows.append(
        (
            "Pass 1: the target travels about 50% less than in simulation",
            f"target / sim in [{low}, {high}] and Welch p < 0.05",
            f"target / sim = {ratio1:.2f} (means over runs); Welch p = {_p(p[0])}",
            _verdict(low <= ratio1 <= high and significant, f"ratio {ratio1:.2f}"),
        )
    )
    one = "" if runs > 1 else " (one run: no test possible)"
    rows.append(
        (
            "From about pass 5 on: no significant difference between sim and target",
            f"Welch p > 0.05 in every pass from some pass <= {CLOSE_BY} on",
            f"first such pass: {first if first else 'none'}{one}",
            _verdict(
                first is not None and first <= CLOSE_BY and runs > 1,
                f"first pass {first}" if first else "no such pass",
            ),
        )
    )
    return rows + _baseline_claims(rep, int(rep.trials[0, (first or passes) - 1]))


def _truth_claims(rep: Replication) -> list[Claim]:
    if rep.true_lags is None or rep.true_increases is None:
        return [("Estimates converge to the hidden values", "-", "this target has no truth", "n/a")]
    if not rep.mass_names or not rep.lag_names:
        return [
            ("Estimates converge to the hidden values", "-", "masses or lags not estimated", "n/a")
        ]
    passes = rep.sim.shape[1]
    recovered = lag_recovery(rep.lags, rep.true_lags)
    errors = mass_error(rep.increases, rep.true_increases)[-1]
    lag_err = np.abs(rep.lags[:, -1] - rep.true_lags).mean()
    est = rep.config.estimation
    lag_rel = lag_err / max(est.max_lag, 1)
    mass_rel = errors.mean() / est.max_mass_increase
    best = [0, 1, 3, 7]
    paper = rep.mass_names == MASS_NAMES
    in_best = errors[best].mean() if paper else 0.0
    others = errors[[b for b in range(len(errors)) if b not in best]].mean() if paper else 0.0
    order = ", ".join(str(b) for b in np.argsort(errors)[:4] + 1)
    rows: list[Claim] = [
        (
            "Lags converge to the true values in all runs",
            f"every run x sensor within 1 step at pass {passes}",
            f"{recovered[-1]:.0%} of runs x sensors within 1 step at pass {passes} "
            f"(pass 1: {recovered[0]:.0%})",
            _verdict(recovered[-1] == 1.0, f"{recovered[-1]:.0%}"),
        ),
        (
            "Masses converge less well than lags",
            "final mean error as a share of the range: masses > lags",
            f"final mean error: masses {errors.mean():.2f} kg ({mass_rel:.0%} of range), "
            f"lags {lag_err:.2f} steps ({lag_rel:.0%} of range)",
            _verdict(mass_rel > lag_rel, f"masses {mass_rel:.0%}, lags {lag_rel:.0%}"),
        ),
    ]
    if not paper:  # Table 1's bodies: only the paper's quadruped has them
        return rows
    return rows + [
        (
            "Masses converge best for bodies 1, 2, 4 and 8",
            "mean final error of bodies 1, 2, 4, 8 below that of the others",
            f"final mean error {in_best:.2f} kg for bodies 1, 2, 4, 8 vs {others:.2f} kg for "
            f"the others; smallest errors: bodies {order}",
            _verdict(in_best < others, f"{in_best:.2f} vs {others:.2f} kg"),
        ),
    ]


def _baseline_claims(rep: Replication, trials: int) -> list[Claim]:
    rows: list[Claim] = []
    evo = [b["target_evolution"] for b in rep.baselines if b]
    if evo:
        evo_trials = np.mean([e["trials"] for e in evo])
        reached = sum(e["reached"] for e in evo)
        rows.append(
            (
                "About 5 target trials, against thousands when evolving on the target",
                "EEA <= 6 trials to the pass above; evolution on the target >= 1000 trials",
                f"EEA: {trials} trials (to the pass above); evolution on the target: "
                f"{evo_trials:.0f} trials on average, reached the EEA's final distance in "
                f"{reached}/{len(evo)} runs",
                _verdict(
                    trials <= 6 and evo_trials >= 1000,
                    f"{trials} vs {evo_trials:.0f} trials",
                ),
            )
        )
    prior = [b["random_prior"]["target_distance"] for b in rep.baselines if b]
    if prior:
        _, pv = welch(rep.target[:, -1], np.array(prior))
        final = rep.target[:, -1].mean()
        rows.append(
            (
                "The EEA beats a random simulator from the prior (SPEC §11's control)",
                "final target distance higher, Welch p < 0.05",
                f"final target distance {final:.2f} m vs {np.mean(prior):.2f} m; "
                f"Welch p = {_p(pv)}",
                _verdict(final > np.mean(prior) and pv < 0.05, f"p = {_p(pv)}"),
            )
        )
    return rows
