"""Estimation on hidden targets drawn at random from the prior (eea.study.random_targets).

For each of N targets drawn from the estimation prior (and each named extra target), and
each run seed: one run of the cycle at the configuration's settings (the paper's
exploration by default) with ``--cycle`` as its estimation optimizer records the target
trials; then every optimizer of ``--optimizers`` re-estimates those trials chained, and
each pass is scored against the truth. Everything is resumable: runs are ordinary run
directories under OUT/runs/, scores go to OUT/scores.json as each finishes, and the same
command started again does only what is missing. The table's conclusions are drawn on the
random targets; the named ones are extra rows.

    python examples/experiments/random_targets.py --out OUT [--targets 20] [--seeds 1 2] \
        [--passes 10] [--cycle multistart] [--optimizers ga multistart] \
        [--extra paper examples/targets/dev.toml] [--config FILE] [--workers 2] \
        [--family random|sparse]
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.targets import load_target
from eea.study.families import FAMILIES
from eea.study.random_targets import (
    chain_scores,
    record_run,
    summary,
    trapped,
)


def _job(args: tuple) -> tuple[str, dict | None]:
    """Worker: record one run (or find it done) and score it with every optimizer missing."""
    out, config_path, spec, seed, passes, cycle, optimizers, done = args
    base = load_config(config_path)
    config = base.replace("run", seed=seed, passes=passes, threads=1)
    config = config.replace("estimation", optimizer=cycle)
    engine = make_engine(config.run.engine, 1)
    run = record_run(
        Path(out) / "runs" / f"{Path(spec.name).stem}_s{seed}", Problem.build(config), spec, engine
    )
    scores = {}
    for name in optimizers:
        key = f"{Path(spec.name).stem}/s{seed}/{name}"
        if key not in done:
            scores[key] = chain_scores(run, engine, name, passes)
    return str(run), scores


def main() -> None:
    """Record what is missing, score it, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", help="the robot and settings (default: the paper's)")
    parser.add_argument("--targets", type=int, default=20)
    parser.add_argument("--target-seed", type=int, default=2026)
    parser.add_argument(
        "--family",
        choices=tuple(FAMILIES),
        default="random",
        help="the hidden targets' family (eea.study.families.FAMILIES)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--passes", type=int, default=10)
    parser.add_argument("--cycle", default="multistart", help="optimizer of the recorded runs")
    parser.add_argument(
        "--optimizers",
        nargs="+",
        default=["ga", "multistart"],
        help="[estimation] optimizers; NAME+VALUE... for one with another drive or guide "
        "(multistart+replay+continuous)",
    )
    parser.add_argument("--extra", nargs="*", default=[], help="named targets (extra rows)")
    parser.add_argument("--trials", type=int, nargs="+", default=[3, 5, 10])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--table-only", action="store_true")
    parser.add_argument("--plot", help="PNG: mass error over trials per optimizer (random targets)")
    parser.add_argument("--summary", help="JSON: the summary figures per optimizer and group")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "scores.json"
    scores = json.loads(path.read_text()) if path.exists() else {}
    base = load_config(args.config)
    problem = Problem.build(base)
    draw = FAMILIES[args.family]
    randoms = draw(problem, args.targets, args.target_seed)
    named = [load_target(t, base.estimation.max_lag) for t in args.extra]
    jobs = [
        (str(out), args.config, spec, seed, args.passes, args.cycle, args.optimizers, set(scores))
        for spec in randoms + named
        for seed in args.seeds
        if any(f"{Path(spec.name).stem}/s{seed}/{o}" not in scores for o in args.optimizers)
    ]
    if jobs and not args.table_only:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for run, found in pool.map(_job, jobs):
                scores.update(found)
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(scores, indent=1))
                tmp.replace(path)
                print(f"{run}: scored {', '.join(found) or 'nothing new'}", flush=True)
    random_names = {Path(s.name).stem for s in randoms}
    print(table(scores, args.optimizers, random_names, args.trials))
    groups = {args.family: random_names} | {Path(s.name).stem: {Path(s.name).stem} for s in named}
    for stem in list(groups)[1:]:
        print(f"\n{stem}:")
        print(table(scores, args.optimizers, groups[stem], args.trials))
    if args.summary:
        doc = {
            group: {
                name: summary(_rows(scores, members, name), tuple(args.trials))
                for name in args.optimizers
                if _rows(scores, members, name)
            }
            for group, members in groups.items()
        }
        Path(args.summary).write_text(json.dumps(doc, indent=1) + "\n")
    if args.plot:
        plot(scores, args.optimizers, random_names, args.plot, args.family)


def _rows(scores: dict, targets: set[str], name: str) -> list[dict]:
    return [v for k, v in scores.items() if k.split("/")[0] in targets and k.endswith(f"/{name}")]


def plot(
    scores: dict, optimizers: list[str], targets: set[str], path: str, family: str = "random"
) -> None:
    """Mean mass error (or the largest relative error) over trials: median and 10-90% band."""
    import numpy as np
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    err_ax, trap_ax = fig.subplots(1, 2)
    for name in optimizers:
        rows = _rows(scores, targets, name)
        if not rows:
            continue
        n = min(len(r["passes"]) for r in rows)
        key = (
            "mean_mass_error" if "mean_mass_error" in rows[0]["passes"][0] else "max_relative_error"
        )
        err = np.array([[r["passes"][p][key] for p in range(n)] for r in rows])
        trials = np.arange(1, n + 1)
        (line,) = err_ax.plot(trials, np.median(err, axis=0), label=f"{name} ({len(rows)} runs)")
        err_ax.fill_between(
            trials,
            np.quantile(err, 0.1, axis=0),
            np.quantile(err, 0.9, axis=0),
            alpha=0.15,
            color=line.get_color(),
        )
        trap = np.array([[trapped(r["passes"][p], True) for p in range(n)] for r in rows])
        trap_ax.plot(trials, trap.mean(axis=0), color=line.get_color(), label=name)
    label = "mean mass error (kg)" if key == "mean_mass_error" else "largest error / range"
    err_ax.set(
        yscale="log",
        xlabel="target trials",
        ylabel=label,
        title=f"{family} targets: median, band 10-90% of runs",
    )
    err_ax.axhline(0.05, color="grey", lw=0.8, ls="--")
    trap_ax.set(
        xlabel="target trials",
        ylabel="share of runs",
        title="trapped: closed-loop fitness > 1e-3 below the truth's",
        ylim=(0, 1.05),
    )
    err_ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)


def table(scores: dict, optimizers: list[str], targets: set[str], trials: list[int]) -> str:
    """The benchmark's table over the runs of ``targets``, one row per optimizer."""
    head = "| optimizer | runs | " + " | ".join(
        f"after {t}: median / p90 / worst mass error (kg), within 0.05 kg, lags exact, close"
        for t in trials
    )
    lines = [
        head + " | trapped runs (passes) | runs with a misfit | s / pass |",
        "|---|---|" + "---|" * len(trials) + "---|---|---|",
    ]
    for name in optimizers:
        rows = [
            v for k, v in scores.items() if k.split("/")[0] in targets and k.endswith(f"/{name}")
        ]
        if not rows:
            continue
        s = summary(rows, tuple(trials))
        cells = []
        for t in trials:
            c = s.get(str(t), {})
            mass = (
                f"{c['median']:.3f} / {c['p90']:.3f} / {c['worst']:.3f}, {c['within']:.0%}"
                if "median" in c
                else "-"
            )
            close = f", {c['close']:.0%}" if "close" in c else ""
            cells.append(f"{mass}, {c.get('lags_exact', 0):.0%}{close}")
        trap = f"{s['trapped_runs']:.0%} ({s['trapped_passes']:.0%})"
        if "+" in name:  # a variant: also trapped as the paper's closed-loop fitness sees it
            trap += f"; closed loop {s['trapped_runs_closed_loop']:.0%}"
            trap += f" ({s['trapped_passes_closed_loop']:.0%})"
        lines.append(
            f"| {name} | {s['runs']} | "
            + " | ".join(cells)
            + f" | {trap} | {s['misfit_runs']:.0%} | {s['seconds_per_pass']:.1f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
