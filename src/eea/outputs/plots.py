"""The report's figures (matplotlib, written as PNG files; no screen needed).

Each figure is a `matplotlib.figure.Figure` of its own, drawn without pyplot, so nothing
here switches the user's global backend or keeps figures alive.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from eea.robot.quadruped import SENSOR_NAMES
from eea.study.stats import mean_sd

LIGHT, DARK = "#bbbbbb", "#555555"


def _panel(
    ax: Axes,
    x: np.ndarray,
    series: np.ndarray,
    truth: float | None,
    title: str,
    bounds: tuple[float, float],
    spread: np.ndarray | None = None,
) -> None:
    """One unknown: every run's estimate (runs, passes) per pass, the truth circled.

    The y axis spans the whole range [low, high] that the estimation searches; ``spread``
    (runs, passes) draws each run's estimate +- its spread as a faint band.
    """
    if spread is not None:
        for run, sd in zip(series, spread):
            ax.fill_between(x, run - sd, run + sd, color="C0", alpha=0.08, lw=0)
    ax.plot(x, series.T, color=DARK, alpha=0.5, lw=0.8)
    if truth is not None:
        ax.axhline(truth, color="C3", ls="--", lw=1)
        ax.plot([x[-1]], [truth], "o", mfc="none", mec="C3", ms=8)
    low, high = bounds
    span = max(high - low, 1e-9)
    ax.set_ylim(low - 0.03 * span, high + 0.03 * span)
    ax.set_title(title)


_TITLES = {
    "mass_increase": "mass +kg",
    "lag": "lag (steps)",
    "friction": "friction",
    "gain": "gain x",
    "force_limit": "force limit",
    "damping": "damping",
}


def panel_title(column: str) -> str:
    """A parameter column's panel title: ``body 1: mass +kg``, ``T1: lag (steps)``, ..."""
    for prefix, what in sorted(_TITLES.items(), key=lambda kv: -len(kv[0])):
        if column.startswith(prefix + "_"):
            label = column[len(prefix) + 1 :]
            if label.isdigit():  # the quadruped's numbered bodies and sensors
                label = (
                    f"body {label}" if prefix == "mass_increase" else SENSOR_NAMES[int(label) - 1]
                )
            return f"{label}: {what}"
    return column


def figure4(
    values: np.ndarray,
    names: tuple[str, ...],
    truth: np.ndarray | None,
    ranges: np.ndarray,
    path: Path,
    spreads: np.ndarray | None = None,
    columns: int = 9,
) -> None:
    """Every run's best estimate per pass, for each estimated parameter, truth marked.

    Panels run row by row, ``columns`` to a row, in gene order (for the paper: the 9
    masses, then the 8 lags).

    Args:
        values: (runs, passes, p) estimates.
        names: (p,) their columns.
        truth: (p,) true values, or None where the target has no known truth.
        ranges: (p, 2) the range each parameter is searched in.
        path: where to write the PNG.
        spreads: (runs, passes, p) each estimate's spread (`eea.cycle.uncertainty`), drawn as
            bands, or None.
        columns: panels per row.
    """
    runs, passes, p = values.shape
    x = np.arange(1, passes + 1)
    kinds = [next((k for k in _TITLES if n.startswith(k + "_")), n) for n in names]
    paper_like = set(kinds) <= {"mass_increase", "lag"} and p <= 2 * columns
    breaks = [0] + [k for k in range(1, p) if paper_like and kinds[k] != kinds[k - 1]]
    columns = columns if paper_like else min(columns, p)
    # rows: masses on one row and lags on the next (the paper's layout), else row by row
    cells: list[int] = []
    for start, stop in zip(breaks, breaks[1:] + [p]):
        for k in range(start, stop):
            cells.append(k)
        while len(cells) % columns:
            cells.append(-1)
    rows = max(1, -(-len(cells) // columns))
    fig = Figure(figsize=(22, 2.75 * rows))
    axes = np.atleast_2d(fig.subplots(rows, columns, sharex=True))
    for cell, ax in zip(cells + [-1] * (rows * columns - len(cells)), axes.ravel()):
        if cell < 0:
            ax.axis("off")
            continue
        low, high = ranges[cell]
        t = None if truth is None else float(truth[cell])
        sd = None if spreads is None else spreads[:, :, cell]
        _panel(ax, x, values[:, :, cell], t, panel_title(names[cell]), (low, high), sd)
    for ax in axes[-1]:
        ax.set_xlabel("pass")
    fig.suptitle(f"Figure 4: best estimate per pass, {runs} runs (lines); truth dashed")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def figure5(
    first: dict[str, np.ndarray], last: dict[str, np.ndarray], passes: tuple[int, int], path: Path
) -> None:
    """One run's centre-of-mass path, forward against height, in simulation and on target.

    Args:
        first: the first pass's arrays (``sim_com``, ``target_com``: (steps + 1, 3)).
        last: the last pass's arrays.
        passes: the numbers of those passes.
        path: where to write the PNG.
    """
    fig = Figure(figsize=(10, 6))
    axes = fig.subplots(2, 1, sharex=True)
    for ax, arrays, p in zip(axes, (first, last), passes):
        for key, lw, color, label in (
            ("sim_com", 0.8, "C0", "simulated robot"),
            ("target_com", 2.2, "k", "target robot"),
        ):
            if key in arrays:  # a target may not measure its centre of mass
                ax.plot(arrays[key][:, 0], arrays[key][:, 2], lw=lw, color=color, label=label)
        ax.set_title(f"controller C_{p}")
        ax.set_ylabel("height (m)")
        ax.legend(loc="upper left")
    axes[1].set_xlabel("forward distance (m)")
    fig.suptitle("Figure 5: centre of mass with the same controller")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def figure6(sim: np.ndarray, target: np.ndarray, path: Path) -> None:
    """Per pass, mean simulated and target distance over runs, error bars of 2 SD.

    Args:
        sim: (runs, passes) simulated distances.
        target: (runs, passes) target distances.
        path: where to write the PNG.
    """
    runs, passes = sim.shape
    x = np.arange(1, passes + 1)
    fig = Figure(figsize=(11, 4.5))
    ax = fig.subplots()
    for shift, series, color, label in (
        (-0.2, sim, LIGHT, "simulated robot"),
        (0.2, target, DARK, "target robot"),
    ):
        mean, sd = mean_sd(series)
        ax.bar(x + shift, mean, 0.4, yerr=2 * sd, color=color, capsize=2, label=label)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xticks(x)
    ax.set_xlabel("pass (= target trials spent)")
    ax.set_ylabel("forward distance (m)")
    ax.set_title(f"Figure 6: distance of C_i, mean over {runs} runs, error bars 2 SD")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def baselines_figure(
    eea_target: np.ndarray,
    points: dict[str, tuple[np.ndarray, np.ndarray]],
    curves: list[list[tuple[int, float]]],
    path: Path,
) -> None:
    """Target distance against target trials spent, for the EEA and the baselines.

    Args:
        eea_target: (runs, passes) target distance of C_i (pass i costs i trials).
        points: baseline name -> ((runs,) trials spent, (runs,) target distance reached).
        curves: per run, evolution on the target: (trials, best distance so far) points.
        path: where to write the PNG.
    """
    fig = Figure(figsize=(9, 5))
    ax = fig.subplots()
    passes = eea_target.shape[1]
    x = np.arange(1, passes + 1)
    eea_mean, eea_sd = mean_sd(eea_target)
    ax.errorbar(
        x,
        eea_mean,
        yerr=eea_sd if eea_target.shape[0] > 1 else None,
        color="C0",
        marker="o",
        capsize=2,
        label="EEA: C_i on the target (mean, 1 SD)",
    )
    for i, curve in enumerate(curves):
        if curve:
            t, d = zip(*curve)
            ax.plot(
                t,
                d,
                color="C1",
                alpha=0.4,
                lw=0.8,
                label="evolution on the target (best so far, per run)" if i == 0 else None,
            )
    markers = {
        "no_estimation": "s",
        "target_evolution": "X",
        "noise_injection": "^",
        "random_prior": "D",
        "domain_randomisation": "v",
        "oracle": "*",
    }
    for k, (name, (trials, dist)) in enumerate(points.items()):
        ax.errorbar(
            [trials.mean()],
            [dist.mean()],
            yerr=mean_sd(dist[:, None])[1] if dist.size > 1 else None,
            color=f"C{k + 2}",
            marker=markers.get(name, "o"),
            ms=9,
            capsize=3,
            ls="none",
            label=f"{name.replace('_', ' ')} (mean, 1 SD)",
        )
    ax.set_xscale("log")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("target trials spent (log scale)")
    ax.set_ylabel("target distance (m)")
    ax.set_title("Target distance against target trials: EEA and baselines")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def sensitivity_figure(relative: dict[str, np.ndarray], path: Path) -> None:
    """Per pass, how much C_i's distance moves under tiny changes of its simulator.

    Args:
        relative: perturbation name -> (runs, passes) SD of the distance over the
            perturbed simulators divided by |distance| (`eea.study.sensitivity`).
        path: where to write the PNG.
    """
    fig = Figure(figsize=(9, 4.5))
    ax = fig.subplots()
    for k, (name, rel) in enumerate(relative.items()):
        x = np.arange(1, rel.shape[1] + 1)
        ax.plot(x, 100 * rel.mean(axis=0), marker="o", color=f"C{k}", label=name)
    ax.set_xlabel("pass")
    ax.set_ylabel("distance SD / |distance| (%)")
    ax.set_ylim(bottom=0)
    ax.set_title("Sensitivity of C_i in its simulator: masses +-delta kg, lags +-1 step")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def comparison_figure(
    sides: dict[str, tuple[np.ndarray, np.ndarray]],
    curves: list[list[tuple[int, float]]],
    path: Path,
) -> None:
    """Two replications on the same seeds: transfer per pass, target distance per trial.

    Args:
        sides: label -> ((runs, passes) predicted distance, (runs, passes) target
            distance).
        curves: evolution on the target, per run: (trials, best distance so far) points.
        path: where to write the PNG.
    """
    fig = Figure(figsize=(14, 4.8))
    (left, right) = fig.subplots(1, 2)
    for k, (label, (predicted, target)) in enumerate(sides.items()):
        x = np.arange(1, target.shape[1] + 1)
        ratio = target.mean(axis=0) / predicted.mean(axis=0)
        left.plot(x, ratio, marker="o", color=f"C{k}", label=label)
        mean, sd = mean_sd(target)
        right.errorbar(x, mean, yerr=sd, marker="o", capsize=2, color=f"C{k}", label=label)
    left.axhline(1.0, color="k", lw=0.5)
    left.axhline(0.9, color="k", lw=0.5, ls=":")
    left.set_xlabel("pass")
    left.set_ylabel("mean target / mean predicted distance")
    left.set_title("Transfer: target against the simulator's prediction")
    left.legend(fontsize=8)
    passes = next(iter(sides.values()))[1].shape[1]
    best = curve_at(curves, np.arange(1, passes + 1))
    if best is not None:
        right.plot(
            np.arange(1, passes + 1),
            best.mean(axis=0),
            color="C3",
            ls="--",
            label="evolution on the target (best so far, mean)",
        )
    right.axhline(0, color="k", lw=0.5)
    right.set_xlabel("target trials spent")
    right.set_ylabel("target distance (m), mean and 1 SD")
    right.set_title("Target distance against target trials")
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def curve_at(curves: list[list[tuple[int, float]]], trials: np.ndarray) -> np.ndarray | None:
    """Best-so-far target distance of each run's target evolution after ``trials`` trials.

    A curve records (trials, best) after each generation; between two records the best
    so far is the earlier one's, and before the first record there is none (NaN).

    Returns:
        (runs, len(trials)) distances, or None without curves.
    """
    rows = []
    for curve in curves:
        if not curve:
            continue
        t = np.array([c[0] for c in curve])
        d = np.array([c[1] for c in curve])
        idx = np.searchsorted(t, trials, side="right") - 1
        rows.append(np.where(idx >= 0, d[np.clip(idx, 0, None)], np.nan))
    return np.array(rows) if rows else None
