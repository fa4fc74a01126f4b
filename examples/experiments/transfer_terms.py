"""Where the transfer ratio goes on a noisy target: the simulator's error or the noise.

For each finished run of a noisy simulated target (a directory with truth.toml whose
target has ``[target.noise]``), each pass from ``--from-pass`` on: the pass's trial
controller is tried again on its target, clean (the noise-free truth, once) and with the
target's noise over ``--draws`` fresh trials (numbered from ``--first-trial``, past any
run's own and the champion checks' of `eea.study.noisy_targets`), with all its terms and
with each term alone (the redrawn parameters, the sensors with the touch flips, the start
jitter). Each is divided by the distance the pass predicted (the controller's in the
pass's estimate): clean / predicted is what the simulator's error costs the transfer,
noisy / clean what the noise costs on top. Written per run and pass (resumable JSON);
printed: the mean ratio of every variant over all passes read.

    python examples/experiments/transfer_terms.py --out FILE.json [--from-pass 5] \
        [--draws 12] RUN [RUN ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.problem import Problem
from eea.rollout import Engine, make_engine
from eea.runs.store import load_pass, read_passes
from eea.runs.target_noise import NoiseSpec
from eea.runs.targets import SimulatedTarget, read_truth

VARIANTS = ("clean", "full", "parameters", "sensors", "start")
"""What each controller is tried with: no noise, all of it, and each term alone."""


def variants(noise: NoiseSpec) -> dict[str, NoiseSpec | None]:
    """The target's noise, whole and term by term (same seed: the same draws per term)."""
    return {
        "clean": None,
        "full": noise,
        "parameters": NoiseSpec(seed=noise.seed, parameters=noise.parameters),
        "sensors": NoiseSpec(
            seed=noise.seed,
            sensor_sd=noise.sensor_sd,
            sensor_sd_by_kind=noise.sensor_sd_by_kind,
            touch_flip=noise.touch_flip,
        ),
        "start": NoiseSpec(seed=noise.seed, start_qpos_sd=noise.start_qpos_sd),
    }


def tried(run: Path, first: int, draws: int, first_trial: int, engine: Engine) -> dict:
    """Every pass from ``first`` of ``run``: predicted, trial and the variants' distances (m)."""
    problem = Problem.build(load_config(run / "config.toml"))
    spec = read_truth(run)
    if spec is None or spec.noise is None or not spec.noise.active:
        raise SystemExit(f"{run}: needs a truth.toml with [target.noise]")
    steps = problem.config.exploration.steps
    targets = {
        name: SimulatedTarget(problem.robot, dataclasses.replace(spec, noise=noise), engine)
        for name, noise in variants(spec.noise).items()
    }
    rows = read_passes(run)
    out = {}
    for q in range(first, len(rows) + 1):
        controller = load_pass(run, q)["controller"]
        entry = {
            "predicted": float(rows[q - 1]["predicted_distance"]),
            "trial": float(rows[q - 1]["target_distance"]),
        }
        for name, target in targets.items():
            distances = []
            for k in range(1 if name == "clean" else draws):
                target.trials = first_trial + k - 1  # the next trial is first_trial + k
                distances.append(float(target.trial(controller, steps).distance))
            entry[name] = distances
        out[str(q)] = entry
    return out


def ratios(doc: dict) -> dict[str, np.ndarray]:
    """(passes,) each variant's mean distance over its draws / the predicted distance."""
    out: dict[str, list[float]] = {k: [] for k in ("trial", *VARIANTS)}
    for passes in doc.values():
        for entry in passes.values():
            for k in out:
                out[k].append(float(np.mean(entry[k])) / entry["predicted"])
    return {k: np.array(v) for k, v in out.items()}


def main() -> None:
    """Try what ``--out`` lacks and print the mean ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True, help="JSON file of the results (resumed)")
    parser.add_argument("--from-pass", type=int, default=5)
    parser.add_argument("--draws", type=int, default=12)
    parser.add_argument("--first-trial", type=int, default=200_001)
    args = parser.parse_args()
    out = Path(args.out)
    doc = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", 1)
    for name in args.runs:
        run = Path(name)
        if run.name not in doc:
            doc[run.name] = tried(run, args.from_pass, args.draws, args.first_trial, engine)
            out.write_text(json.dumps(doc, indent=1) + "\n")
    r = ratios({Path(n).name: doc[Path(n).name] for n in args.runs})
    print(f"{len(args.runs)} runs, {len(r['trial'])} passes; distance / predicted, mean:")
    for k, v in r.items():
        print(f"  {k:10s} {v.mean():.3f}  (passes below 0.85: {(v < 0.85).mean():.0%})")


if __name__ == "__main__":
    main()
