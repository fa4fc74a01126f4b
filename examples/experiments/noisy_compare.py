"""Two configurations of the noisy-targets benchmark, run by run, against the issue's goals.

Reads two `noisy_targets.py` scores files (``--a``, ``--b``: the same targets, seeds and
level, made with two configurations) and a third holding the noise-free runs (``--clean``,
keys ``TARGET/none/sSEED``), and prints for every run both had finished: the mean mass
error after 5 and after the last pass, target / predicted over passes 5 on (mean and the
lowest pass), and the champion's recorded distance as a share of the noise-free run's; then
the means, each pass's mean transfer over the runs, and the share of single passes below
the goal's 0.85. With ``--json`` the figures are written too.

    python examples/experiments/noisy_compare.py --a SCORES_A.json --b SCORES_B.json \
        --clean SCORES_CLEAN.json [--level realistic] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

GOAL = 0.85
"""The issue's transfer goal: target / predicted in every pass from 5."""


def run_figures(run: dict, clean: dict) -> dict:
    """One run's figures (its passes as `noisy_targets.py` scored them)."""
    passes = run["passes"]
    ratios = [p["ratio"] for p in passes[4:]]
    return {
        "mass_5": passes[4]["mean_mass_error"],
        "mass_last": passes[-1]["mean_mass_error"],
        "ratios_from_5": ratios,
        "champion": passes[-1]["champion"],
        "champion_share": passes[-1]["champion"] / clean["passes"][-1]["champion"],
    }


def compare(a: dict, b: dict, clean: dict, level: str) -> dict:
    """Per run and overall figures of both configurations on the runs both finished."""
    keys = sorted(
        k
        for k in a
        if f"/{level}/" in k
        and k in b
        and len(a[k]["passes"]) == len(b[k]["passes"])
        and k.replace(f"/{level}/", "/none/") in clean
    )
    out: dict = {"runs": keys, "a": {}, "b": {}}
    for side, scores in (("a", a), ("b", b)):
        rows = [run_figures(scores[k], clean[k.replace(f"/{level}/", "/none/")]) for k in keys]
        ratios = np.array([r["ratios_from_5"] for r in rows])
        out[side] = {
            "per_run": dict(zip(keys, rows)),
            "mass_5": float(np.mean([r["mass_5"] for r in rows])),
            "mass_last": float(np.mean([r["mass_last"] for r in rows])),
            "ratio_from_5": float(ratios.mean()),
            "ratio_per_pass": ratios.mean(axis=0).tolist(),
            "share_below_goal": float((ratios < GOAL).mean()),
            "champion": float(np.mean([r["champion"] for r in rows])),
            "champion_share": float(np.mean([r["champion_share"] for r in rows])),
        }
    return out


def table(doc: dict) -> str:
    """The run-by-run table and the summary lines."""
    lines = [
        "| run | mass error after 5 / last (kg): A | B | target / predicted from pass 5, "
        "mean (lowest): A | B | champion, share of the noise-free run's: A | B |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in doc["runs"]:
        cells = []
        for what in ("mass", "ratio", "champion"):
            for side in ("a", "b"):
                r = doc[side]["per_run"][k]
                if what == "mass":
                    cells.append(f"{r['mass_5']:.3f} / {r['mass_last']:.3f}")
                elif what == "ratio":
                    rs = r["ratios_from_5"]
                    cells.append(f"{np.mean(rs):.2f} ({min(rs):.2f})")
                else:
                    cells.append(f"{r['champion']:.2f} m, {r['champion_share']:.2f}")
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    a, b = doc["a"], doc["b"]
    lines.append(
        f"| **mean of {len(doc['runs'])}** | {a['mass_5']:.3f} / {a['mass_last']:.3f} "
        f"| {b['mass_5']:.3f} / {b['mass_last']:.3f} | {a['ratio_from_5']:.2f} "
        f"| {b['ratio_from_5']:.2f} | {a['champion']:.2f} m, {a['champion_share']:.2f} "
        f"| {b['champion']:.2f} m, {b['champion_share']:.2f} |"
    )
    for side in ("a", "b"):
        f = doc[side]
        lines.append(
            f"{side.upper()}: mean target / predicted per pass from 5: "
            f"{' '.join(f'{x:.3f}' for x in f['ratio_per_pass'])}; single passes below "
            f"{GOAL}: {f['share_below_goal']:.0%}"
        )
    return "\n".join(lines)


def main() -> None:
    """Read, compare, print (and write)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a", required=True, help="scores.json of configuration A")
    parser.add_argument("--b", required=True, help="scores.json of configuration B")
    parser.add_argument("--clean", required=True, help="scores.json with the noise-free runs")
    parser.add_argument("--level", default="realistic")
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    read = lambda p: json.loads(Path(p).read_text())  # noqa: E731
    doc = compare(read(args.a), read(args.b), read(args.clean), args.level)
    if not doc["runs"]:
        raise SystemExit(f"error: no run at level {args.level!r} is in both --a and --b")
    print(table(doc))
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
