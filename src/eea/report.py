"""``eea report DIR``: figures 4-6, the claims table and the baselines, as Markdown + PNG.

DIR is a replication (``run_NNN/`` directories) or a single run directory.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eea import plots
from eea.config import Config, load_config, read_toml
from eea.errors import RunDirError
from eea.rollout import Engine
from eea.sensitivity import perturbation_names, run_sensitivity
from eea.simparams import LAG_NAMES, MASS_NAMES
from eea.stats import (
    first_pass_not_significant,
    lag_recovery,
    mass_error,
    mean_sd,
    welch,
    welch_per_pass,
)
from eea.store import load_pass, read_passes
from eea.target import parse_target

SENSITIVITY_SAMPLES = 8
SENSITIVITY_COLUMN = "mass_1e-03"
"""The perturbation the per-pass table shows."""

BASELINE_NAMES = ("no_estimation", "target_evolution", "noise_injection", "random_prior")


@dataclass(frozen=True)
class Replication:
    """The passes of every run of a replication, as arrays (runs, passes, ...).

    Attributes:
        dirs: the run directories.
        sim: (runs, passes) simulated distance of C_i.
        target: (runs, passes) target distance of C_i.
        trials: (runs, passes) target trials spent.
        increases: (runs, passes, 9) estimated mass increases.
        lags: (runs, passes, 8) estimated lags.
        fitness: (runs, passes) estimation fitness.
        predicted: (runs, passes) the exploration ensemble's predicted distance of C_i
            (the simulated distance without an ensemble, and in runs from before it).
        predicted_sd: (runs, passes) the prediction's SD (0 without an ensemble).
        spreads: (runs, passes, 17) each estimate's spread, or None for runs made before
            eea recorded it.
        true_increases: (9,) the truth, or None for a target without one (a real robot).
        true_lags: (8,) the truth, or None.
        baselines: per run, its baselines.json (or None).
        config: the first run's configuration (every run of a replication shares it, but
            for the seed).
    """

    dirs: list[Path]
    sim: np.ndarray
    target: np.ndarray
    trials: np.ndarray
    increases: np.ndarray
    lags: np.ndarray
    fitness: np.ndarray
    predicted: np.ndarray
    predicted_sd: np.ndarray
    spreads: np.ndarray | None
    true_increases: np.ndarray | None
    true_lags: np.ndarray | None
    baselines: list[dict | None]
    config: Config


def load_replication(path: Path) -> Replication:
    """Read every run under ``path`` (or ``path`` itself, a single run).

    Only runs that finished every pass count, if any did (a replication still running
    reports its finished runs); otherwise runs are cut to the fewest passes any of them
    finished, so that arrays line up.

    Raises:
        RunDirError: if there is no finished pass to report.
    """
    dirs = sorted(d for d in path.glob("run_*") if (d / "passes.csv").exists())
    if not dirs and (path / "passes.csv").exists():
        dirs = [path]
    rows = [read_passes(d) for d in dirs]
    dirs = [d for d, r in zip(dirs, rows) if r]
    rows = [r for r in rows if r]
    if not rows:
        raise RunDirError(f"{str(path)!r} holds no finished pass to report")
    config = load_config(dirs[0] / "config.toml")
    passes = config.run.passes
    complete = [i for i, r in enumerate(rows) if len(r) == passes]
    if complete and len(complete) < len(rows):
        dirs, rows = [dirs[i] for i in complete], [rows[i] for i in complete]
    n = min(len(r) for r in rows)

    def col(name: str, fallback: str | None = None) -> np.ndarray:
        if fallback is not None and name not in rows[0][0]:
            return col(fallback) * (0.0 if fallback == "pass" else 1.0)
        return np.array([[row[name] for row in r[:n]] for r in rows])

    truth = None
    if (dirs[0] / "truth.toml").exists():
        truth = parse_target(read_toml(dirs[0] / "truth.toml", "target"), "truth.toml", 10**6)
    baselines = []
    for d in dirs:
        file = d / "baselines.json"
        try:
            baselines.append(json.loads(file.read_text()) if file.exists() else None)
        except (OSError, ValueError) as err:
            raise RunDirError(
                f"{str(file)!r} is damaged ({err}); delete it and run eea replicate again "
                "to recompute it"
            ) from None
    return Replication(
        dirs=dirs,
        sim=col("sim_distance"),
        target=col("target_distance"),
        trials=col("target_trials"),
        increases=np.stack([col(m) for m in MASS_NAMES], axis=2),
        lags=np.stack([col(lag) for lag in LAG_NAMES], axis=2),
        fitness=col("estimation_fitness"),
        predicted=col("predicted_distance", "sim_distance"),
        predicted_sd=col("predicted_sd", "pass"),
        spreads=(
            np.stack([col(f"{n}_sd") for n in (*MASS_NAMES, *LAG_NAMES)], axis=2)
            if all(f"{n}_sd" in r[0] for r in rows for n in (*MASS_NAMES, *LAG_NAMES))
            else None
        ),
        true_increases=None if truth is None else truth.masses - config.robot.default_masses,
        true_lags=None if truth is None else truth.lags,
        baselines=baselines,
        config=config,
    )


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _ratio(a: float, b: float) -> str:
    return "n/a" if b == 0 else f"{a / b:.2f}"


def _p(x: float) -> str:
    return "n/a" if math.isnan(x) else (f"{x:.3f}" if x >= 0.001 else f"{x:.1e}")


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
    with the number measured.
    """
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
    passes = rep.sim.shape[1]
    recovered = lag_recovery(rep.lags, rep.true_lags)
    errors = mass_error(rep.increases, rep.true_increases)[-1]
    lag_err = np.abs(rep.lags[:, -1] - rep.true_lags).mean()
    lag_rel, mass_rel = lag_err / 20, errors.mean() / 3
    best = [0, 1, 3, 7]
    in_best = errors[best].mean()
    others = errors[[b for b in range(9) if b not in best]].mean()
    order = ", ".join(str(b) for b in np.argsort(errors)[:4] + 1)
    return [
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


def _pm(x: np.ndarray) -> str:
    """Mean ± sample SD of (runs,) values."""
    m, sd = mean_sd(np.asarray(x, dtype=float)[:, None])
    return f"{m[0]:.2f} ± {sd[0]:.2f}"


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def sensitivity_arrays(
    rep: Replication, engine: Engine, samples: int = SENSITIVITY_SAMPLES
) -> dict[str, np.ndarray]:
    """Relative distance spread of every run's C_i per perturbation (cached per run).

    Returns:
        perturbation name -> (runs, passes) SD / |distance| (`eea.sensitivity`).
    """
    passes = rep.sim.shape[1]
    names = perturbation_names()
    out = {n: np.zeros((len(rep.dirs), passes)) for n in names}
    for r, d in enumerate(rep.dirs):
        spreads = run_sensitivity(d, engine, samples, 0, list(range(1, passes + 1)), cache=True)
        for p, rows in spreads.items():
            for x in rows:
                out[x.name][r, p - 1] = x.relative
    return out


def _inside(rep: Replication) -> np.ndarray:
    """(passes,) share of runs whose target distance lies within the prediction +-2 SD."""
    return (np.abs(rep.target - rep.predicted) <= 2 * rep.predicted_sd).mean(axis=0)


def _videos(rep: Replication, path: Path) -> list[str]:
    """Render (once) and link the first run's first and last pass as MP4 (`eea.video`)."""
    from eea.errors import EeaError
    from eea.video import make_video

    run = rep.dirs[0]
    passes = rep.sim.shape[1]
    side = (run / "truth.toml").exists()
    lines = ["## Videos", ""]
    (path / "videos").mkdir(exist_ok=True)
    for p in sorted({1, passes}):
        file = path / "videos" / f"{run.name}_pass_{p:03d}.mp4"
        if not file.exists():
            try:
                make_video(run, p, file, side)
            except EeaError as err:
                return ["## Videos", "", f"Not rendered: {err}.", ""]
        what = "simulator (left) and target (right)" if side else "simulator"
        lines.append(f"- [`{run.name}`, C_{p}: {what}](videos/{file.name})")
    return [*lines, ""]


def write_report(
    path: Path, title: str = "eea report", engine: Engine | None = None, video: bool = False
) -> Path:
    """Write ``path/report.md`` and its figures; return the report's path.

    Args:
        path: a replication or a run directory.
        title: the report's title (a replication's is made from replication.json).
        engine: measures the sensitivity of every C_i (`eea.sensitivity`, cached in each
            run's sensitivity.json); None leaves the sensitivity out.
        video: render (unless already there) and link videos of the first run's first and
            last pass in ``path/videos/``.
    """
    rep = load_replication(path)
    meta = path / "replication.json"
    if title == "eea report" and meta.exists():
        info = json.loads(meta.read_text())
        title = (
            f"eea replication: preset {info.get('preset')}, {info.get('runs')} runs, "
            f"seed {info.get('seed')}"
        )
    runs, passes = rep.sim.shape
    est = rep.config.estimation
    plots.figure4(
        rep.increases,
        rep.lags,
        rep.true_increases,
        rep.true_lags,
        path / "figure4.png",
        (est.max_mass_increase, float(est.max_lag)),
        rep.spreads,
    )
    first_pass, last_pass = load_pass(rep.dirs[0], 1), load_pass(rep.dirs[0], passes)
    plots.figure5(first_pass, last_pass, (1, passes), path / "figure5.png")
    plots.figure6(rep.sim, rep.target, path / "figure6.png")
    p = welch_per_pass(rep.sim, rep.target)
    if rep.true_lags is not None and rep.true_increases is not None:
        recovered = lag_recovery(rep.lags, rep.true_lags)
        errors = mass_error(rep.increases, rep.true_increases)
    else:
        recovered = np.full(passes, np.nan)
        errors = np.full((passes, 9), np.nan)
    sim_m, sim_sd = mean_sd(rep.sim)
    tgt_m, tgt_sd = mean_sd(rep.target)
    pred_m, _ = mean_sd(rep.predicted)
    ensemble = bool((rep.predicted_sd > 0).any())
    inside = _inside(rep)
    sens = None if engine is None else sensitivity_arrays(rep, engine)
    if sens is not None:
        plots.sensitivity_figure(sens, path / "sensitivity.png")
    per_pass = [
        [
            str(i + 1),
            str(int(rep.trials[0, i])),
            f"{sim_m[i]:.2f} ± {sim_sd[i]:.2f}",
            f"{tgt_m[i]:.2f} ± {tgt_sd[i]:.2f}",
            _ratio(tgt_m[i], sim_m[i]),
            _p(p[i]),
            f"{pred_m[i]:.2f}",
            _ratio(tgt_m[i], pred_m[i]),
            f"{inside[i]:.0%}" if ensemble else "n/a",
            "n/a" if sens is None else f"{sens[SENSITIVITY_COLUMN][:, i].mean():.1%}",
            "n/a" if math.isnan(recovered[i]) else f"{recovered[i]:.0%}",
            f"{errors[i].mean():.2f}",
            " ".join(f"{e:.2f}" for e in errors[i]),
        ]
        for i in range(passes)
    ]
    parts = [
        f"# {title}",
        "",
        f"{runs} runs x {passes} passes, from `{path}`. Distances in metres (mean ± 1 SD over "
        "runs); Welch's t-test between simulated and target distances of the same controllers. "
        "Predicted: the exploration ensemble's mean distance of C_i over a fresh draw of its "
        "members (the simulated distance without an ensemble).",
        "",
        "## Claims of the paper",
        "",
        _table(["claim", "holds if", "measured", "holds"], [list(c) for c in claims(rep)]),
        "",
        "## Per pass",
        "",
        _table(
            [
                "pass",
                "target trials",
                "sim distance",
                "target distance",
                "target / sim",
                "Welch p",
                "predicted",
                "target / predicted",
                "target inside predicted ± 2 SD",
                f"distance SD at {SENSITIVITY_COLUMN}",
                "lags within 1 step",
                "mean mass error (kg)",
                "mass error per body 1-9 (kg)",
            ],
            per_pass,
        ),
        "",
        "## Figures",
        "",
        "![Figure 4](figure4.png)",
        "",
        "Figure 4: each run's best estimate of the 9 mass increases and 8 lags after each pass;"
        " the truth dashed, circled; bands: each estimate +- its spread (the values the"
        " recordings cannot tell from it, `eea.uncertainty`).",
        "",
        f"![Figure 5](figure5.png)\n\nFigure 5: run `{rep.dirs[0].name}`, centre of mass"
        f" (forward against height) of C_1 and C_{passes} in simulation (thin) and on the"
        " target (thick).",
        "",
        "![Figure 6](figure6.png)\n\nFigure 6: per pass, mean distance of C_i in simulation"
        " (light) and on the target (dark), error bars 2 SD.",
        "",
    ]
    if sens is not None:
        parts += [
            "![Sensitivity](sensitivity.png)\n\nSensitivity: per pass, the SD of C_i's"
            f" distance over {SENSITIVITY_SAMPLES} copies of its simulator with every mass"
            " moved by +-delta kg (or every lag by -1, 0 or +1 step), as a share of its"
            " distance, mean over runs (`eea sensitivity`).",
            "",
        ]
    if any(rep.baselines):
        parts += _baselines_section(rep, path)
    if video:
        parts += _videos(rep, path)
    out = path / "report.md"
    out.write_text("\n".join(parts))
    return out


def _baselines_section(rep: Replication, path: Path) -> list[str]:
    have = [b for b in rep.baselines if b]
    rows = [
        [
            "EEA (final pass)",
            f"{rep.trials[0, -1]:.0f}",
            _pm(rep.target[:, -1]),
            f"best pass per run: {np.max(rep.target, axis=1).mean():.2f}",
        ]
    ]
    points: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in BASELINE_NAMES:
        results = [b[name] for b in have]
        trials = np.array([r["trials"] for r in results], dtype=float)
        if name == "no_estimation":
            dist = np.array([np.mean(r["target_distances"]) for r in results])
            note = "mean over its transferred controllers"
        elif name == "target_evolution":
            dist = np.array([r["best_target_distance"] for r in results])
            note = f"reached the EEA's final distance in {sum(r['reached'] for r in results)}"
            note += f"/{len(results)} runs"
        else:
            dist = np.array([r["target_distance"] for r in results])
            note = f"sim distance {np.mean([r['sim_distance'] for r in results]):.2f}"
        points[name] = (trials, dist)
        rows.append(
            [
                name.replace("_", " "),
                f"{trials.mean():.0f}",
                _pm(dist),
                note,
            ]
        )
    curves = [b["target_evolution"]["curve"] for b in have]
    plots.baselines_figure(rep.target, points, curves, path / "baselines.png")
    return [
        "## Baselines",
        "",
        f"On the same {len(have)} seeds and target. Target distance: mean ± 1 SD over runs.",
        "",
        _table(["method", "target trials", "target distance (m)", "note"], rows),
        "",
        "![Baselines](baselines.png)",
        "",
        "Target distance against target trials spent (log scale).",
        "",
    ]
