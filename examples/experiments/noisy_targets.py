"""The cycle against noisy targets drawn from the prior (eea.study.noisy_targets).

For each of N quadruped targets drawn from the estimation prior (the benchmark of random
targets' draw), each noise level (factors on the realistic noise model) and each run
seed: one run of the cycle in the loop at the configuration's settings, against that
target with that noise. Every pass is scored against the truth (mass error, lags, target /
predicted distance, champion), and the champion is tried on the noise-free target and on
fresh noisy trials. ``--unmodelled KIND:NAME:VALUE`` adds, for every target, a hidden
difference no unknown models (e.g. ``geom_friction:*:0.7``), run at each noisy level.
Resumable like the random-targets benchmark: runs are run directories under OUT/runs/,
scores go to OUT/scores.json, and the same command started again does only what is
missing.

The noise's seed (``[target.noise] seed``) is ``--noise-seed`` (default 0) in every run,
as in the published runs: trial k of every run then draws the same noise (the same floor
friction, say), so the runs sample one realisation of it. With ``--independent-noise``
each (target, run seed) draws its own, seeded by (``--noise-seed``, target index, run
seed). OUT remembers which was used and refuses the other.

    python examples/experiments/noisy_targets.py --out OUT [--config FILE] [--targets 6] \
        [--seeds 1 2] [--passes 10] [--levels none realistic high] \
        [--unmodelled geom_friction:*:0.7 [--unmodelled-levels realistic]] [--workers 2] \
        [--noise-seed 0] [--independent-noise] [--summary FILE.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.study.noisy_targets import LEVELS, score_run, with_noise
from eea.study.random_targets import draw_targets, record_run


def _job(args: tuple) -> tuple[str, dict]:
    out, config_path, spec, seed, passes, key = args
    config = load_config(config_path).replace("run", seed=seed, passes=passes, threads=1)
    engine = make_engine(config.run.engine, 1)
    problem = Problem.build(config)
    run = record_run(Path(out) / "runs" / key.replace("/", "_"), problem, spec, engine)
    return key, score_run(run, problem, engine)


def noise_seed(base: int, independent: bool, target: int, seed: int) -> int:
    """The noise seed of one run: ``base``, or one drawn from (base, target index, seed)."""
    if not independent:
        return base
    return int(np.random.SeedSequence((base, target, seed)).generate_state(1)[0])


def _noise_mode(out: Path, base: int, independent: bool) -> None:
    """Record how OUT's runs seed their noise; refuse a call that would mix two ways."""
    mode = {"noise_seed": base, "independent_noise": independent}
    path = out / "noise.json"
    if path.exists():
        had = json.loads(path.read_text())
        if had != mode:
            raise SystemExit(
                f"error: {out} holds runs made with --noise-seed {had['noise_seed']}"
                f"{' --independent-noise' if had['independent_noise'] else ''}; "
                "use those or another --out"
            )
    elif mode != {"noise_seed": 0, "independent_noise": False}:
        scores = out / "scores.json"
        made = json.loads(scores.read_text()) if scores.exists() else {}
        if any("/none/" not in key for key in made):  # noise-free runs have no noise seed
            raise SystemExit(
                f"error: {out} holds noisy runs with the shared noise seed 0; use another --out"
            )
        path.write_text(json.dumps(mode) + "\n")


def main() -> None:
    """Run what is missing, score it, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", help="the settings (default: eea's defaults)")
    parser.add_argument("--targets", type=int, default=6)
    parser.add_argument("--target-seed", type=int, default=2026)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--passes", type=int, default=10)
    parser.add_argument("--levels", nargs="+", default=list(LEVELS), choices=list(LEVELS))
    parser.add_argument("--unmodelled", help="KIND:NAME:VALUE, a hidden difference")
    parser.add_argument(
        "--unmodelled-levels", nargs="+", choices=list(LEVELS), help="default: --levels"
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--table-only", action="store_true")
    parser.add_argument("--summary", help="JSON: the table's figures")
    parser.add_argument("--noise-seed", type=int, default=0, help="[target.noise] seed")
    parser.add_argument(
        "--independent-noise", action="store_true", help="a noise seed per target and seed"
    )
    args = parser.parse_args()
    if args.noise_seed < 0:
        raise SystemExit(f"error: --noise-seed must be >= 0, got {args.noise_seed}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _noise_mode(out, args.noise_seed, args.independent_noise)
    path = out / "scores.json"
    scores = json.loads(path.read_text()) if path.exists() else {}
    problem = Problem.build(load_config(args.config))
    targets = draw_targets(problem, args.targets, args.target_seed)
    groups: dict[str, list[tuple]] = {}
    for level in args.levels:
        groups[level] = [(t, level) for t in targets]
    if args.unmodelled:
        kind, name, value = args.unmodelled.split(":")
        extra = ((kind, name, float(value)),)
        odd = [
            dataclasses.replace(t, name=f"{t.name}+{kind}", parameters=t.parameters + extra)
            for t in targets
        ]
        for level in args.unmodelled_levels or args.levels:
            groups[f"{level}+{kind}={value}"] = [(t, level) for t in odd]
    jobs, keys = [], {}
    for group, members in groups.items():
        keys[group] = []
        for at, (spec, level) in enumerate(members):  # in target order: at is its index
            for seed in args.seeds:
                key = f"{spec.name}/{level}/s{seed}"
                keys[group].append(key)
                if key not in scores and key not in [j[-1] for j in jobs]:
                    drawn = noise_seed(args.noise_seed, args.independent_noise, at, seed)
                    noisy = with_noise(spec, LEVELS[level], drawn)
                    jobs.append((str(out), args.config, noisy, seed, args.passes, key))
    if jobs and not args.table_only:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for key, found in pool.map(_job, jobs):
                scores[key] = found
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(scores, indent=1))
                tmp.replace(path)
                print(f"{key}: scored", flush=True)
    base = {k.split("/")[0] + "/" + k.split("/")[2]: v for k, v in scores.items() if "/none/" in k}
    doc = {g: figures([scores[k] for k in ks if k in scores], ks, base) for g, ks in keys.items()}
    print(table(doc))
    if args.summary:
        Path(args.summary).write_text(json.dumps(doc, indent=1) + "\n")


def figures(rows: list[dict], keys: list[str], base: dict[str, dict]) -> dict:
    """The table's figures over the runs of one group."""
    if not rows:
        return {"runs": 0}
    n = min(len(r["passes"]) for r in rows)

    def mass(p: int) -> np.ndarray:
        return np.array([r["passes"][min(p, n) - 1]["mean_mass_error"] for r in rows])

    late = range(min(4, n - 1), n)
    ratio = np.array([[r["passes"][p]["ratio"] or np.nan for p in late] for r in rows])
    champion = np.array([r["passes"][n - 1]["champion"] for r in rows])
    clean = np.array([r["champion_clean"] for r in rows])
    checks = [np.mean(r["champion_checks"]) for r in rows if r["champion_checks"]]
    paired = [
        (r["champion_clean"], base[k.split("/")[0].split("+")[0] + "/" + k.split("/")[2]])
        for r, k in zip(rows, keys)
        if k.split("/")[0].split("+")[0] + "/" + k.split("/")[2] in base
    ]
    paired = [(a, b["champion_clean"]) for a, b in paired]
    out = {
        "runs": len(rows),
        "passes": n,
        "mass_5": [float(np.median(mass(5))), float(mass(5).mean()), float(mass(5).max())],
        "mass_last": [float(np.median(mass(n))), float(mass(n).mean()), float(mass(n).max())],
        "lags_exact_last": float(np.mean([r["passes"][n - 1]["lags_exact"] for r in rows])),
        "ratio_from_5": float(np.nanmean(ratio)) if ratio.size else None,
        "ratio_from_5_worst_pass": float(np.nanmin(np.nanmean(ratio, axis=0)))
        if ratio.size
        else None,
        "champion_recorded": float(champion.mean()),
        "champion_clean": float(clean.mean()),
        "champion_checks": float(np.mean(checks)) if checks else None,
        "champion_vs_noise_free": (
            float(np.sum([a for a, _ in paired]) / np.sum([b for _, b in paired]))
            if paired
            else None
        ),
        "statuses_from_5": {
            s: float(
                np.mean(
                    [p["estimate_status"] == s for r in rows for p in r["passes"][late.start :]]
                )
            )
            for s in ("ok", "ambiguous", "misfit")
        },
    }
    return out


def table(doc: dict) -> str:
    """One row per group."""
    lines = [
        "| group | runs | mass error after 5: median / mean / worst (kg) | after the last pass "
        "| lags exact (last) | target / predicted, passes 5+ (mean, worst pass) "
        "| champion: recorded / on the noise-free target / fresh noisy trials (m) "
        "| champion vs noise-free runs | status from pass 5: ok / ambiguous / misfit |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for group, f in doc.items():
        if not f.get("runs"):
            continue
        fmt = lambda v: " / ".join(f"{x:.3f}" for x in v)  # noqa: E731
        checks = f"{f['champion_checks']:.2f}" if f["champion_checks"] is not None else "-"
        vs = f"{f['champion_vs_noise_free']:.2f}" if f["champion_vs_noise_free"] else "-"
        st = f["statuses_from_5"]
        lines.append(
            f"| {group} | {f['runs']} | {fmt(f['mass_5'])} | {fmt(f['mass_last'])} "
            f"| {f['lags_exact_last']:.0%} "
            f"| {f['ratio_from_5']:.2f}, {f['ratio_from_5_worst_pass']:.2f} "
            f"| {f['champion_recorded']:.2f} / {f['champion_clean']:.2f} / {checks} | {vs} "
            f"| {st['ok']:.0%} / {st['ambiguous']:.0%} / {st['misfit']:.0%} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
