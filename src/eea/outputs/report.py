"""``eea report DIR``: figures 4-6, the claims table and the baselines, as Markdown + PNG.

DIR is a replication (``run_NNN/`` directories) or a single run directory.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from eea.outputs import equal_trials, plots
from eea.outputs.changes import changes_section
from eea.outputs.claims import claims
from eea.outputs.markdown import p_value as _p
from eea.outputs.markdown import pm as _pm
from eea.outputs.markdown import ratio as _ratio
from eea.outputs.markdown import table as _table
from eea.outputs.misfits import misfit_section
from eea.rollout import Engine
from eea.runs.lock import locked
from eea.runs.store import load_pass
from eea.study.baselines import BASELINE_NAMES
from eea.study.replication import Replication, load_replication
from eea.study.sensitivity import perturbation_names, run_sensitivity
from eea.study.stats import lag_recovery, mass_error, mean_sd, welch_per_pass

SENSITIVITY_SAMPLES = 8
SENSITIVITY_COLUMN = "mass_1e-03"
"""The perturbation the per-pass table shows."""


def _parameter_rows(rep: Replication) -> list[list[str]]:
    """One row per estimated parameter: its range, final estimate, truth and error."""
    assert rep.values is not None and rep.ranges is not None
    rows = []
    for k, name in enumerate(rep.names):
        final = rep.values[:, -1, k]
        low, high = rep.ranges[k]
        truth = None if rep.true_values is None else float(rep.true_values[k])
        rows.append(
            [
                f"`{name}`",
                f"[{low:g}, {high:g}]",
                f"{final.mean():.3f} ± {final.std():.3f}",
                "n/a" if truth is None else f"{truth:g}",
                "n/a" if truth is None else f"{np.abs(final - truth).mean():.3f}",
            ]
        )
    return rows


def _labels(columns: tuple[str, ...]) -> list[str]:
    return [c.removeprefix("mass_increase_") for c in columns]


def sensitivity_arrays(
    rep: Replication, engine: Engine, samples: int = SENSITIVITY_SAMPLES
) -> dict[str, np.ndarray]:
    """Relative distance spread of every run's C_i per perturbation (cached per run).

    Returns:
        perturbation name -> (runs, passes) SD / |distance| (`eea.study.sensitivity`).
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


def inside_band(target: np.ndarray, predicted: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """Share of the runs with a spread whose target distance lies within predicted +-2 SD.

    A pass explored in one simulator (no ensemble, or trusted: ``trust_misfit``) has no
    spread (SD 0) and says nothing about the band, so it is left out of its pass's share.

    Args:
        target: (runs, passes) target distances.
        predicted: (runs, passes) predicted distances.
        sd: (runs, passes) the predictions' SDs.

    Returns:
        (passes,) the share; NaN for a pass that no run explored with a spread.
    """
    spread = sd > 0
    hit = (np.abs(target - predicted) <= 2 * sd) & spread
    n = spread.sum(axis=0)
    return np.where(n > 0, hit.sum(axis=0) / np.maximum(n, 1), np.nan)


def _videos(rep: Replication, path: Path) -> list[str]:
    """Render (once) and link the first run's first and last pass as MP4 (`eea.outputs.video`)."""
    from eea.errors import EeaError
    from eea.outputs.video import make_video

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
        engine: measures the sensitivity of every C_i (`eea.study.sensitivity`, cached in each
            run's sensitivity.json); None leaves the sensitivity out.
        video: render (unless already there) and link videos of the first run's first and
            last pass in ``path/videos/``.

    Raises:
        LockedError: while another process writes into ``path`` (a run, a replication).
    """
    what = "replication directory" if (path / "replication.json").exists() else "run directory"
    with locked(path, what):
        return _write_report(path, title, engine, video)


def _write_report(path: Path, title: str, engine: Engine | None, video: bool) -> Path:
    rep = load_replication(path)
    meta = path / "replication.json"
    if title == "eea report" and meta.exists():
        info = json.loads(meta.read_text())
        title = (
            f"eea replication: preset {info.get('preset')}, {info.get('runs')} runs, "
            f"seed {info.get('seed')}"
        )
    runs, passes = rep.sim.shape
    assert rep.values is not None and rep.ranges is not None
    plots.figure4(
        rep.values, rep.names, rep.true_values, rep.ranges, path / "figure4.png", rep.all_spreads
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
        errors = np.full((passes, len(rep.mass_names)), np.nan)
    sim_m, sim_sd = mean_sd(rep.sim)
    tgt_m, tgt_sd = mean_sd(rep.target)
    pred_m, _ = mean_sd(rep.predicted)
    ensemble = bool((rep.predicted_sd > 0).any())
    inside = inside_band(rep.target, rep.predicted, rep.predicted_sd)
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
            f"{inside[i]:.0%}" if ensemble and not math.isnan(inside[i]) else "n/a",
            "n/a" if sens is None else f"{sens[SENSITIVITY_COLUMN][:, i].mean():.1%}",
            "n/a" if math.isnan(recovered[i]) else f"{recovered[i]:.0%}",
            f"{errors[i].mean():.2f}" if errors.shape[1] else "n/a",
            " ".join(f"{e:.2f}" for e in errors[i]) or "n/a",
            _statuses(rep, i),
        ]
        for i in range(passes)
    ]
    parts = [
        f"# {title}",
        "",
        f"{runs} runs x {passes} passes, from `{path}`. Distances in metres (mean ± 1 SD over "
        "runs); Welch's t-test between simulated and target distances of the same controllers. "
        "Predicted: the exploration ensemble's mean distance of C_i over a fresh draw of its "
        "members (the simulated distance without an ensemble). The ± 2 SD share counts the "
        "runs whose pass had a spread (a pass explored in one simulator has none).",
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
                f"mass error per body ({', '.join(_labels(rep.mass_names))}) (kg)",
                "estimates " + " / ".join(_status_names(rep)),
            ],
            per_pass,
        ),
        "",
        *_champion_section(rep),
        *changes_section(list(rep.dirs)),
        *misfit_section(list(rep.dirs)),
        "## Estimated parameters after the last pass",
        "",
        _table(
            ["parameter", "range", "estimate (mean ± SD over runs)", "truth", "mean error"],
            _parameter_rows(rep),
        ),
        "",
        "## Figures",
        "",
        "![Figure 4](figure4.png)",
        "",
        f"Figure 4: each run's best estimate of the {len(rep.names)} estimated parameters"
        " after each pass;"
        " the truth dashed, circled"
        + (
            "; bands: each estimate +- its spread (the values the recordings cannot tell"
            " from it, `eea.cycle.uncertainty`)."
            if rep.spreads is not None
            else " (these runs predate the recorded spreads: no bands)."
        ),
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
        parts += equal_trials.section(rep, path)
        parts += _baselines_section(rep, path)
    if video:
        parts += _videos(rep, path)
    out = path / "report.md"
    out.write_text("\n".join(parts))
    return out


def _status_names(rep: Replication) -> tuple[str, ...]:
    """The statuses counted: ok, ambiguous, misfit, and unconverged where a run has it."""
    plain = ("ok", "ambiguous", "misfit")
    some = rep.status is not None and bool((rep.status == "unconverged").any())
    return (*plain, "unconverged") if some else plain


def _statuses(rep: Replication, i: int) -> str:
    """How many runs' estimates after pass i had each status (docs/spec.md §8, §16)."""
    if rep.status is None:
        return "n/a"
    column = list(rep.status[:, i])
    return " / ".join(str(column.count(s)) for s in _status_names(rep))


def _champion_section(rep: Replication) -> list[str]:
    """The champions: per run, the controller that walked farthest on the target."""
    target = np.where(np.isfinite(rep.target), rep.target, -np.inf)
    if not np.isfinite(target).any():
        return []
    so_far = np.maximum.accumulate(target, axis=1)  # (runs, passes): best after each pass
    best_pass = np.argmax(target, axis=1)
    rows = [
        [str(i), str(int(k) + 1), f"{target[i, k]:.2f}", f"{rep.sim[i, k]:.2f}"]
        for i, k in enumerate(best_pass)
    ]
    curve = ", ".join(f"{m:.2f}" for m in so_far.mean(axis=0))
    return [
        "## Champions",
        "",
        "The champion of a run is the controller that walked farthest on the target among "
        "those tried so far (passes.csv `best_target_distance`, `best_pass`; `eea export DIR "
        "--controller` writes it for a robot program). Mean over runs of the champion's "
        f"target distance after each pass: {curve} m.",
        "",
        _table(["run", "champion's pass", "target distance", "sim distance"], rows),
        "",
    ]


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
        results = [b[name] for b in have if name in b]
        if len(results) < len(have):
            continue  # a baseline these runs' eea did not have (or no truth for the oracle)
        trials = np.array([r["trials"] for r in results], dtype=float)
        if name == "no_estimation":
            dist = np.array([np.mean(r["target_distances"]) for r in results])
            note = "mean over its transferred controllers"
        elif name in ("domain_randomisation", "oracle"):
            dist = np.array([np.max(r["target_distances"]) for r in results])
            note = f"best of {trials.mean():.0f}; mean of its controllers "
            note += f"{np.mean([np.mean(r['target_distances']) for r in results]):.2f}"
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
