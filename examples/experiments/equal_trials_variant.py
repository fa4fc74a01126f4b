"""Another EEA configuration against the equal-trials benchmark's runs and baselines.

Runs the EEA alone with ``--config`` on the random targets and seeds of a finished
`equal_trials.py` benchmark (``--base``), in OUT/runs/NAME_sSEED (resumable), and prints,
after n = 1..passes target trials, its champion against the base runs' EEA (or those of
another variant's OUT, ``--reference``), domain randomisation and oracle on the same pairs
(means; pairs ahead, a paired t-test and Welch's; the champion's share of the oracle's best
of n: the mean and median over pairs, and the ratio of the means). BASE may also be a
folder of kept results (``equal_trials.py --keep DIR``), which holds what is compared:
each run's passes.csv and baselines.json.

    python examples/experiments/equal_trials_variant.py --out OUT --base BASE \
        --config FILE [--reference OUT2] [--targets 5] [--seeds 1 2] [--workers 2] \
        [--summary FILE.json] [--trials N] [--keep DIR] [--family random|sparse|undeclared] \
        [--extra TARGET.toml ...]

``--extra`` adds named targets (BASE's runs NAME_sSEED with NAME the file's stem, as
`equal_trials.py --extra` makes them); ``--targets 0 --extra FILE`` compares on those alone.

``--keep DIR`` makes each variant run a benchmark run of its own: BASE's baselines are
copied into it, what they lack for it computed (evolution on the target, whose goal is
the run's final distance), and its results kept in DIR/NAME_sSEED as `equal_trials.py
--keep DIR` keeps them; ``equal_trials.py --config FILE --keep DIR`` (with the same
``--trials``) then makes the configuration's benchmark table and curves from those
copies, and runs only the pairs they lack (a larger ``--targets``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import stats

from eea.config import Config, load_config, to_dict
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.runner import run_config
from eea.runs.store import read_passes
from eea.runs.targets import load_target
from eea.study.baselines import best_so_far
from eea.study.families import FAMILIES
from eea.study.kept_results import keep, with_trials
from eea.study.one_run import BASELINES, ensure_baselines, record_baselines_settings
from eea.study.random_targets import record_run
from eea.study.stats import welch


def _config(path: str, trials: int | None) -> Config:
    """The variant's configuration; ``trials`` as `equal_trials.py --trials` asks them.

    The best-of-N sizes change no run of the EEA; they make its kept copy (``--keep``) the
    run that equal_trials.py asks for with the same ``--trials``.
    """
    return with_trials(load_config(path), trials)


def _job(args: tuple) -> str:
    out, config_path, trials, spec, seed, base, into = args
    config = _config(config_path, trials).replace("run", seed=seed, threads=1)
    problem = Problem.build(config)
    run = Path(out) / "runs" / f"{spec.name}_s{seed}"
    engine = make_engine(config.run.engine, 1)
    run = record_run(run, problem, spec, engine)
    if into is not None:
        if not (run / BASELINES).is_file():
            shutil.copyfile(_run(Path(base), run.name) / BASELINES, run / BASELINES)
        if not ensure_baselines(run, config, spec, engine):  # what BASE's lack for this run
            # nothing lacked: the run's config.toml still says what it holds (a run made
            # without --trials records the config's best-of-N sizes)
            record_baselines_settings(run, config)
        keep(run, Path(into))
    return str(run)


TRUST = ("trust_misfit", "hedge", "start")
"""The [exploration] fields no baseline uses (the baselines explore from random genomes in
simulators of their own): a variant of these may keep BASE's baselines."""
CHECKS = ("misfit_check", "find_missing")
"""The [estimation] fields no baseline uses (what the cycle does after its estimation)."""


def _baseline_inputs(config: Config) -> dict:
    """What a run's baselines depend on, of its configuration ([robot] aside: same targets)."""
    doc = to_dict(config)
    exploration = {k: v for k, v in doc["exploration"].items() if k not in TRUST}
    estimation = {k: v for k, v in doc["estimation"].items() if k not in CHECKS}
    return {"exploration": exploration, "estimation": estimation, "ga": doc["ga"]}


def _run(out: Path, name: str) -> Path:
    """Run ``name`` of an equal_trials.py OUT (OUT/runs/NAME) or of a --keep folder (DIR/NAME)."""
    run = out / "runs" / name
    return run if run.is_dir() else out / name


def main() -> None:
    """Run what is missing, then the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--base", required=True, help="an equal_trials.py OUT or --keep DIR")
    parser.add_argument("--config", required=True)
    parser.add_argument("--reference", help="a variant's OUT to compare with, not BASE's EEA")
    parser.add_argument("--targets", type=int, default=5)
    parser.add_argument("--target-seed", type=int, default=2026)
    parser.add_argument("--extra", nargs="*", default=[], help="named target files")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--summary")
    parser.add_argument(
        "--family",
        choices=sorted(FAMILIES),
        default="random",
        help="the hidden targets' family (eea.study.families.FAMILIES), as BASE's",
    )
    parser.add_argument(
        "--trials",
        type=int,
        help="target trials ([run] passes; default: the config's); more than the runs have "
        "extends them, and BASE's baselines must have as many (equal_trials.py --trials)",
    )
    parser.add_argument(
        "--keep",
        metavar="DIR",
        help="keep each variant run, with BASE's baselines, in DIR as equal_trials.py "
        "--keep does (see above)",
    )
    args = parser.parse_args()
    if args.trials is not None and not 1 <= args.trials <= 1000:
        raise SystemExit(f"error: --trials must be an integer in [1, 1000], got {args.trials}")
    config = _config(args.config, args.trials)
    targets = FAMILIES[args.family](Problem.build(config), args.targets, args.target_seed)
    named = [load_target(t, config.estimation.max_lag) for t in args.extra]
    targets += [replace(s, name=Path(s.name).stem) for s in named]  # all else kept
    names = [f"{t.name}_s{s}" for t in targets for s in args.seeds]
    if args.keep:
        inputs = _baseline_inputs(config)
        for name in names:
            if _baseline_inputs(run_config(_run(Path(args.base), name))) != inputs:
                raise SystemExit(
                    f"error: --keep: {name} of --base was run with other [exploration], "
                    f"[estimation] or [ga] settings than {args.config} (only "
                    f"{', '.join(TRUST + CHECKS)} may differ), so its baselines are not this "
                    "configuration's"
                )
    jobs = [
        (args.out, args.config, args.trials, t, s, args.base, args.keep)
        for t in targets
        for s in args.seeds
    ]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for run in pool.map(_job, jobs):
            print(f"{run}: done", flush=True)
    n = config.run.passes
    keys = ("variant", "EEA", "dr", "none", "oracle")
    curves: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    ratios: dict[str, list[list[float]]] = {"variant": [], "EEA": []}
    for name in names:
        mine, base = Path(args.out) / "runs" / name, _run(Path(args.base), name)
        found = json.loads((base / "baselines.json").read_text())
        reference = _run(Path(args.reference), name) if args.reference else base
        for key, run in (("variant", mine), ("EEA", reference)):
            rows = read_passes(run)[:n]
            curves[key].append(np.array([r["best_target_distance"] for r in rows]))
            ratios[key].append([r["target_distance"] / r["predicted_distance"] for r in rows[4:]])
        curves["dr"].append(best_so_far(found["domain_randomisation"]["target_distances"], n))
        curves["none"].append(best_so_far(found["no_estimation"]["target_distances"], n))
        curves["oracle"].append(best_so_far(found["oracle"]["target_distances"], n))
    c = {k: np.array(v) for k, v in curves.items()}
    lines = [
        f"{len(names)} pairs",
        "| trials | this configuration (of the oracle: mean share, median, mean over mean) "
        "| the base EEA | domain randomisation | no estimation | oracle | vs the base EEA: "
        "pairs ahead, paired p | vs domain randomisation: pairs ahead, paired p, Welch p "
        "| pairs at or ahead of the better alternative: this, the base EEA |",
        "|---|---|---|---|---|---|---|---|",
    ]
    doc: dict = {"pairs": len(names), "trials": []}
    for t in range(n):
        v = c["variant"][:, t]
        p_base = float(stats.ttest_rel(v, c["EEA"][:, t]).pvalue)
        p_dr = float(stats.ttest_rel(v, c["dr"][:, t]).pvalue)
        welch_dr = welch(v, c["dr"][:, t])[1]
        ps = {"p_base": p_base, "p_dr": p_dr, "welch_p_dr": welch_dr}  # NaN is written null
        oracle = c["oracle"][:, t]
        share = v / oracle  # (pairs,) each pair's share of its oracle's best of n
        cell = {k: float(a[:, t].mean()) for k, a in c.items()} | {
            name: None if np.isnan(p) else p for name, p in ps.items()
        }
        cell |= {
            "variant_of_oracle": float(share.mean()),
            "variant_of_oracle_median": float(np.median(share)),
            "variant_of_oracle_means": float(v.mean() / oracle.mean()),
        }
        alternative = np.maximum(c["dr"][:, t], c["none"][:, t])
        cell["at_least_alternative"] = float(np.mean(v >= alternative))
        cell["base_at_least_alternative"] = float(np.mean(c["EEA"][:, t] >= alternative))
        doc["trials"].append(cell)
        lines.append(
            f"| {t + 1} | {cell['variant']:.2f} ({cell['variant_of_oracle']:.2f}, "
            f"{cell['variant_of_oracle_median']:.2f}, {cell['variant_of_oracle_means']:.2f}) "
            f"| {cell['EEA']:.2f} | {cell['dr']:.2f} | {cell['none']:.2f} | {cell['oracle']:.2f} "
            f"| {np.mean(v > c['EEA'][:, t]):.0%}, {p_base:.3f} "
            f"| {np.mean(v > c['dr'][:, t]):.0%}, {p_dr:.3f}, {welch_dr:.3f} "
            f"| {cell['at_least_alternative']:.0%}, {cell['base_at_least_alternative']:.0%} |"
        )
    for key in ratios:
        mean = np.mean(np.array(ratios[key]), axis=0)
        doc[f"ratio_from_5_{key}"] = mean.tolist()
        lines.append(f"target / predicted from pass 5, {key}: {np.round(mean, 3).tolist()}")
    print("\n".join(lines))
    if args.summary:
        Path(args.summary).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
