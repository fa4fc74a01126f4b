"""The EEA against what a practitioner would do instead, at equal target trials.

For each of N quadruped targets drawn from the estimation prior (the random-targets
benchmark's draw), each named extra target and each run seed: one run of the cycle and
its baselines (`eea.study.baselines.run_baselines`, the oracle included), in a run
directory OUT/runs/NAME_sSEED (resumable: the same command started again does only what
is missing). Then, after n = 1..passes target trials: the EEA's champion against the best
of the first n controllers of domain randomisation, no estimation and the oracle, over the
random (target, seed) pairs: mean distance, the share of pairs where the EEA is ahead, a
paired t-test and Welch's t-test (the issue's), and each method's distance as a share of
the oracle's best of n.

    python examples/experiments/equal_trials.py --out OUT [--config FILE] [--targets 5] \
        [--seeds 1 2] [--extra paper] [--workers 2] [--summary FILE.json] [--plot FILE.png] \
        [--robot NAME] [--trials N] [--keep DIR] [--family random|sparse]

``--trials N`` asks N target trials of every method; runs made with fewer are extended
(`eea resume --passes`, and the best-of-N baselines' further controllers), so the first
trials stay as they were.

``--keep DIR`` keeps each finished run's results (passes.csv, baselines.json, config.toml,
run.json and kept.json, the robot file's digest: `eea.study.kept_results`) in
DIR/NAME_sSEED, and takes a run from there, instead of running it again, where OUT lacks it
and the kept copy holds what this command asks for.
Committed beside the summary, DIR lets a later sitting on another machine add pairs to the
benchmark (a larger ``--targets``) without the run directories of the first ones.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import stats

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.store import read_passes
from eea.runs.targets import load_target
from eea.study.baselines import best_so_far
from eea.study.families import FAMILIES
from eea.study.kept_results import keep, kept, with_trials
from eea.study.one_run import ensure_baselines
from eea.study.random_targets import record_run
from eea.study.stats import welch

METHODS = ("domain_randomisation", "no_estimation", "oracle")


def _job(args: tuple) -> str:
    """One (target, seed) pair's run and baselines; the folder its results are read from."""
    out, config_path, trials, spec, seed, into = args
    config = with_trials(load_config(config_path), trials).replace("run", seed=seed, threads=1)
    run = Path(out) / "runs" / f"{spec.name}_s{seed}"
    if into is not None and not (run / "checkpoint.json").exists():
        copy = kept(Path(into), run.name, config)
        if copy is not None:
            return str(copy)
    engine = make_engine(config.run.engine, 1)
    problem = Problem.build(config)
    run = record_run(run, problem, spec, engine)
    ensure_baselines(run, config, spec, engine)
    if into is not None:
        keep(run, Path(into))
    return str(run)


def curves(run: Path, n: int) -> dict[str, np.ndarray]:
    """(n,) the best target distance after 1..n trials of the EEA and each baseline.

    Also ``transfer``: (n,) each pass's target distance over its predicted distance.
    """
    rows = read_passes(run)[:n]
    base = json.loads((run / "baselines.json").read_text())
    out = {"EEA": np.array([r["best_target_distance"] for r in rows])}
    out["transfer"] = np.array([r["target_distance"] / r["predicted_distance"] for r in rows])
    for name in METHODS:
        out[name] = best_so_far(base[name]["target_distances"], n)
    return out


def main() -> None:
    """Run what is missing, then the table over the random pairs (and each extra)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--config")
    parser.add_argument("--targets", type=int, default=5)
    parser.add_argument("--target-seed", type=int, default=2026)
    parser.add_argument(
        "--family",
        choices=tuple(FAMILIES),
        default="random",
        help="the hidden targets' family (eea.study.families.FAMILIES)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--extra", nargs="*", default=[])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--summary")
    parser.add_argument("--plot", help="PNG: the random targets' curves, mean and 1 SD")
    parser.add_argument("--robot", default="quadruped", help="the robot's name in the plot")
    parser.add_argument(
        "--trials",
        type=int,
        help="target trials for every method ([run] passes, [baselines] best_of and "
        "no_estimation_trials; default: the config's). More than the runs have extends them",
    )
    parser.add_argument(
        "--keep",
        metavar="DIR",
        help="keep each finished run's results in DIR, and take runs from there (see above)",
    )
    args = parser.parse_args()
    out = Path(args.out)
    if args.trials is not None and not 1 <= args.trials <= 1000:
        raise SystemExit(f"error: --trials must be an integer in [1, 1000], got {args.trials}")
    if args.targets < 0 or (args.targets == 0 and not args.extra):
        raise SystemExit(
            f"error: --targets must be an integer >= 0 (0 with --extra), got {args.targets}"
        )
    base = with_trials(load_config(args.config), args.trials)
    problem = Problem.build(base)
    draw = FAMILIES[args.family]
    randoms = draw(problem, args.targets, args.target_seed)
    named = [load_target(t, base.estimation.max_lag) for t in args.extra]
    named = [replace(s, name=Path(s.name).stem) for s in named]  # all else kept
    pairs = [(s, seed) for s in randoms + named for seed in args.seeds]
    jobs = [(str(out), args.config, args.trials, s, seed, args.keep) for s, seed in pairs]
    found: dict[str, Path] = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for run in pool.map(_job, jobs):
            found[Path(run).name] = Path(run)
            print(f"{run}: done", flush=True)
    n = base.run.passes
    groups = {"random": [s.name for s in randoms]} if randoms else {}  # --targets 0: none
    groups |= {s.name: [s.name] for s in named}
    doc = {}
    for group, names in groups.items():
        runs = [found[f"{name}_s{seed}"] for name in names for seed in args.seeds]
        rows = [curves(r, n) for r in runs]
        doc[group] = figures(rows)
        if group == "random" and args.plot:
            plot(rows, args.plot, args.robot)
        print(f"\n{group} ({len(runs)} runs)")
        print(table(doc[group]))
    if args.summary:
        Path(args.summary).write_text(json.dumps(doc, indent=1) + "\n")


def plot(rows: list[dict[str, np.ndarray]], path: str, robot: str = "quadruped") -> None:
    """Each method's best distance against trials: mean over (target, seed) pairs, 1 SD."""
    from matplotlib.figure import Figure

    labels = {
        "EEA": "EEA: its champion",
        "domain_randomisation": "domain randomisation: best of n",
        "no_estimation": "no estimation: best of n",
        "oracle": "oracle (exploration in the truth): best of n",
    }
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    for k, (m, label) in enumerate(labels.items()):
        d = np.array([r[m] for r in rows])
        x = np.arange(1, d.shape[1] + 1)
        mean, sd = d.mean(axis=0), d.std(axis=0, ddof=1)
        ax.plot(x, mean, marker="o", ms=3, color=f"C{k}", label=label)
        ax.fill_between(x, mean - sd, mean + sd, color=f"C{k}", alpha=0.12)
    ax.set(
        xlabel="target trials",
        ylabel="farthest walk on the target so far (m)",
        title=f"Random {robot} targets at equal target trials ({len(rows)} pairs)",
    )
    ax.legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=110)


def figures(rows: list[dict[str, np.ndarray]]) -> dict:
    """Per trial count: each method's mean, its share of the oracle, the EEA's lead."""
    n = len(rows[0]["EEA"])
    stack = {m: np.array([r[m] for r in rows]) for m in ("EEA", *METHODS)}
    oracle = stack["oracle"]
    out: dict = {"runs": len(rows), "trials": []}
    for t in range(n):
        cell: dict = {"n": t + 1}
        for m, d in stack.items():
            cell[m] = float(d[:, t].mean())
            share = d[:, t] / oracle[:, t]  # (pairs,) each pair's share of its oracle
            cell[f"{m}_of_oracle"] = float(np.mean(share))
            # robust to one pair far above its oracle: the median share, the ratio of means
            cell[f"{m}_of_oracle_median"] = float(np.median(share))
            cell[f"{m}_mean_over_oracle_mean"] = float(d[:, t].mean() / oracle[:, t].mean())
        for m in ("domain_randomisation", "no_estimation"):
            diff = stack["EEA"][:, t] - stack[m][:, t]
            cell[f"ahead_of_{m}"] = float(np.mean(diff > 0))
            p = stats.ttest_rel(stack["EEA"][:, t], stack[m][:, t]).pvalue if len(rows) > 1 else 1
            cell[f"p_{m}"] = float(p)
            cell[f"welch_p_{m}"] = welch(stack["EEA"][:, t], stack[m][:, t])[1]  # the test
        cell["transfer"] = float(np.mean([r["transfer"][t] for r in rows]))
        out["trials"].append(cell)
    return out


def table(f: dict) -> str:
    """One row per number of target trials."""
    lines = [
        "| trials | EEA champion (m, of oracle: mean, median share) | domain randomisation "
        "best of n | "
        "no estimation best of n | oracle best of n (m) | EEA ahead of DR: pairs, paired p, "
        "Welch p | "
        "EEA ahead of no estimation: pairs, p | EEA target / predicted |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in f["trials"]:
        cells = [f"{c['EEA']:.2f} ({c['EEA_of_oracle']:.0%}, {c['EEA_of_oracle_median']:.0%})"]
        cells += [
            f"{c[m]:.2f} ({c[f'{m}_of_oracle']:.0%})"
            for m in ("domain_randomisation", "no_estimation")
        ]
        lines.append(
            f"| {c['n']} | " + " | ".join(cells) + f" | {c['oracle']:.2f} "
            f"| {c['ahead_of_domain_randomisation']:.0%}, {c['p_domain_randomisation']:.3f}, "
            f"{c['welch_p_domain_randomisation']:.3f} "
            f"| {c['ahead_of_no_estimation']:.0%}, {c['p_no_estimation']:.3f} "
            f"| {c['transfer']:.2f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
