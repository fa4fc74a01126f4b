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

With ``--ensemble K`` the passes ``--passes`` are instead explored again from the run's
own state after the pass before (its estimate, best distinct estimates and spreads; the
pass's own generators) with ``[exploration] ensemble = K`` and ``ensemble_source =
"uncertainty"`` (eea's default exploration since 0.7), and that controller, predicted
as the cycle predicts it (the ensemble's mean over a fresh draw), is tried like the
run's own (clean, and with the whole noise), and printed beside the run's own
controllers of the same passes (from a ``--plain`` file made without ``--ensemble``):
does an exploration robust to the estimate's error transfer better, and does it walk as
far?

    python examples/experiments/transfer_terms.py --out FILE.json [--from-pass 5] \
        [--draws 12] RUN [RUN ...]
    python examples/experiments/transfer_terms.py RUN [RUN ...] --out ENS.json \
        --ensemble 4 --passes 5 7 9 --plain FILE.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from eea.config import load_config
from eea.cycle.exploration import explore_pass
from eea.cycle.metrics import forward_distance
from eea.cycle.problem import Problem
from eea.rollout import Engine, make_engine
from eea.runs.checkpoint import row_spreads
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


def _targets(
    run: Path, problem: Problem, engine: Engine, names: tuple[str, ...] = VARIANTS
) -> dict[str, SimulatedTarget]:
    """The run's target in the variants ``names`` (clean, whole noise, each term alone)."""
    spec = read_truth(run)
    if spec is None or spec.noise is None or not spec.noise.active:
        raise SystemExit(f"{run}: needs a truth.toml with [target.noise]")
    return {
        name: SimulatedTarget(problem.robot, dataclasses.replace(spec, noise=noise), engine)
        for name, noise in variants(spec.noise).items()
        if name in names
    }


def _tried_on(
    targets: dict[str, SimulatedTarget], controller: np.ndarray, steps: int, draws: int, first: int
) -> dict[str, list[float]]:
    """A controller's distances (m) on every variant: once clean, ``draws`` trials else."""
    out = {}
    for name, target in targets.items():
        distances = []
        for k in range(1 if name == "clean" else draws):
            target.trials = first + k - 1  # the next trial is first + k
            distances.append(float(target.trial(controller, steps).distance))
        out[name] = distances
    return out


def tried(run: Path, first: int, draws: int, first_trial: int, engine: Engine) -> dict:
    """Every pass from ``first`` of ``run``: predicted, trial and the variants' distances (m)."""
    problem = Problem.build(load_config(run / "config.toml"))
    targets = _targets(run, problem, engine)
    steps = problem.config.exploration.steps
    rows = read_passes(run)
    out = {}
    for q in range(first, len(rows) + 1):
        controller = load_pass(run, q)["controller"]
        entry = {
            "predicted": float(rows[q - 1]["predicted_distance"]),
            "trial": float(rows[q - 1]["target_distance"]),
        }
        entry.update(_tried_on(targets, controller, steps, draws, first_trial))
        out[str(q)] = entry
    return out


def explored_again(
    run: Path, passes: list[int], k: int, draws: int, first_trial: int, engine: Engine
) -> dict:
    """Passes of ``run`` explored again with the uncertainty ensemble of ``k`` members.

    Returns:
        Per pass: ``predicted`` (the ensemble's prediction, m), ``predicted_plain`` (the
        controller's distance in the estimate alone) and the variants' distances.
    """
    config = load_config(run / "config.toml").replace(
        "exploration", ensemble=k, ensemble_source="uncertainty"
    )
    problem = Problem.build(config)
    robot = problem.robot
    targets = _targets(run, problem, engine, ("clean", "full"))
    steps = config.exploration.steps
    rows = read_passes(run)
    out = {}
    for q in passes:
        if not 2 <= q <= len(rows):
            raise SystemExit(f"error: --passes must lie in 2..{len(rows)} for {run}, got {q}")
        before = load_pass(run, q - 1)
        estimate, top = np.asarray(before["estimate"]), np.asarray(before["top_estimates"])
        found = explore_pass(problem, engine, q, estimate, top, row_spreads(rows[q - 2]))
        controller = found.controller
        entry = {
            "predicted": found.predicted,
            "predicted_plain": float(forward_distance(found.sim.com[0], robot.forward)),
        }
        entry.update(_tried_on(targets, controller, steps, draws, first_trial))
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


def compare(again: dict, plain: dict) -> None:
    """Print the redone explorations' transfer and distance beside the runs' own."""
    pairs = [
        (plain[run][q], entry)
        for run, passes in again.items()
        for q, entry in passes.items()
        if q in plain.get(run, {})
    ]
    if not pairs:
        raise SystemExit("error: --plain holds none of these runs' passes")
    print(f"{len(pairs)} passes: distance / predicted (share below 0.85), noisy distance (m)")
    means = []
    for name, side in (("the run's own", 0), ("explored again", 1)):
        clean = np.array([p[side]["clean"][0] / p[side]["predicted"] for p in pairs])
        noisy = np.array([np.mean(p[side]["full"]) / p[side]["predicted"] for p in pairs])
        far = np.array([np.mean(p[side]["full"]) for p in pairs])
        means.append(far)
        print(
            f"  {name:15s} clean {clean.mean():.3f} ({(clean < 0.85).mean():.0%}), "
            f"noisy {noisy.mean():.3f} ({(noisy < 0.85).mean():.0%}), walks {far.mean():.2f}"
        )
    d = means[1] - means[0]
    t = d.mean() / (d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan")
    print(
        f"  walks farther again - own: {d.mean():+.2f} m, in {(d > 0).mean():.0%}, paired t {t:.2f}"
    )


def main() -> None:
    """Try what ``--out`` lacks and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True, help="JSON file of the results (resumed)")
    parser.add_argument("--from-pass", type=int, default=5)
    parser.add_argument("--draws", type=int, default=12)
    parser.add_argument("--first-trial", type=int, default=200_001)
    parser.add_argument("--ensemble", type=int, default=0, help="K: explore the passes again")
    parser.add_argument("--passes", type=int, nargs="+", default=[5, 7, 9])
    parser.add_argument("--plain", help="the runs' own controllers' file (for --ensemble)")
    args = parser.parse_args()
    if args.draws < 1:
        raise SystemExit(f"error: --draws must be >= 1, got {args.draws}")
    if args.ensemble == 1 or args.ensemble < 0:
        raise SystemExit(f"error: --ensemble must be 0 (off) or >= 2, got {args.ensemble}")
    out = Path(args.out)
    doc = json.loads(out.read_text()) if out.exists() else {}
    engine = make_engine("auto", 1)
    for name in args.runs:
        run = Path(name)
        if run.name in doc:
            continue
        if args.ensemble:
            found = explored_again(
                run, args.passes, args.ensemble, args.draws, args.first_trial, engine
            )
        else:
            found = tried(run, args.from_pass, args.draws, args.first_trial, engine)
        doc[run.name] = found
        out.write_text(json.dumps(doc, indent=1) + "\n")
    mine = {Path(n).name: doc[Path(n).name] for n in args.runs}
    if args.ensemble:
        if args.plain:
            compare(mine, json.loads(Path(args.plain).read_text()))
        return
    r = ratios(mine)
    print(f"{len(args.runs)} runs, {len(r['trial'])} passes; distance / predicted, mean:")
    for k, v in r.items():
        print(f"  {k:10s} {v.mean():.3f}  (passes below 0.85: {(v < 0.85).mean():.0%})")


if __name__ == "__main__":
    main()
