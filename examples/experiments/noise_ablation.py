"""Which noise term misleads the estimation? The same controllers, one term at a time.

Takes a finished run against a simulated target (its truth.toml and its tried
controllers), re-records those controllers' trials with one noise term of the realistic
model switched on at a time (`eea.study.noisy_targets.REALISTIC`), and estimates chained
from them (the run's optimizer and seed) with the estimation's ``drive`` of ``--drive``.
Per pass it prints (estimation fitness, the truth's fitness, mean mass error (kg), lags
exact).

    python examples/experiments/noise_ablation.py RUN [--passes 6] \
        [--drive closed_loop|replay] [--metric rolling_mean|smoothed] \
        [--terms none sensor touch start friction all] [--decay] [--header H] \
        [--start recorded|keyframe]

``--decay`` instead scores the truth itself against each term's noisy trials (400 steps),
in 20-step windows starting at steps 0, 20, 50, 100, 200 and 380 (the truth's simulator
driven in closed loop, or by the recorded inputs with ``--drive replay``): whether the
noise's effect on the series fades with time or grows.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.cycle.scoring import estimation_fitness
from eea.rollout import make_engine
from eea.runs.ledger import Ledger
from eea.runs.runner import read_run
from eea.runs.target_noise import NoiseSpec
from eea.runs.targets import SimulatedTarget, read_truth
from eea.search.base import ESTIMATION, pass_rng
from eea.study.noisy_targets import REALISTIC

TERMS = {
    "none": NoiseSpec(),
    "sensor": NoiseSpec(sensor_sd=REALISTIC.sensor_sd),
    "touch": NoiseSpec(touch_flip=REALISTIC.touch_flip),
    "start": NoiseSpec(start_qpos_sd=REALISTIC.start_qpos_sd),
    "friction": NoiseSpec(parameters=REALISTIC.parameters),
    "all": REALISTIC,
}


def main() -> None:
    """One chained estimation per term."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--passes", type=int, default=6)
    parser.add_argument("--drive", default="closed_loop", choices=("closed_loop", "replay"))
    parser.add_argument("--terms", nargs="+", default=list(TERMS), choices=list(TERMS))
    parser.add_argument("--metric", default="rolling_mean", choices=("rolling_mean", "smoothed"))
    parser.add_argument("--decay", action="store_true")
    parser.add_argument("--header", type=int, help="the estimation's header (default: the run's)")
    parser.add_argument(
        "--start", default="recorded", choices=("recorded", "keyframe"), help="[estimation] start"
    )
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    run = Path(args.run)
    config, _, _ = read_run(run)
    config = config.replace("estimation", drive=args.drive, metric=args.metric, start=args.start)
    if args.header:
        config = config.replace("estimation", header=args.header)
    problem = Problem.build(config)
    space, spec = problem.space, read_truth(run)
    if spec is None:
        raise SystemExit(f"{run} has no truth.toml")
    truth = spec.truth(problem.robot, space)
    engine = make_engine("c", 1)
    ledger = Ledger(run)
    controllers = [ledger.read(i)[0].controller for i in range(1, args.passes + 1)]
    if args.decay:
        decay(problem, spec, controllers, args.terms, args.drive == "replay", args.start)
        return
    found_all = {}
    for name in args.terms:
        noisy = dataclasses.replace(spec, noise=TERMS[name])
        target = SimulatedTarget(problem.robot, noisy, engine)
        recordings = [target.trial(c, config.exploration.steps) for c in controllers]
        start = carried = None
        rows = []
        for q in range(1, args.passes + 1):
            rng = pass_rng(config.run.seed, q, ESTIMATION)
            found = estimate(problem, engine, recordings[:q], rng, start, carried=carried)
            start, carried = found.genome, found.population
            evaluate = estimation_fitness(problem, engine, recordings[:q])
            truth_fitness = float(evaluate(space.encode(truth))[0][0])
            err = np.abs(space.decode(found.genome)[0] - truth)
            rows.append(
                (
                    round(found.fitness, 4),
                    round(truth_fitness, 4),
                    round(float(err[space.is_mass].mean()), 3),
                    bool((err[space.is_lag] == 0).all()),
                )
            )
        found_all[name] = rows
        print(name, rows, flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(found_all, indent=1) + "\n")


def decay(
    problem: Problem, spec, controllers: list, terms: list[str], replay: bool, start: str
) -> None:
    """The truth's fitness on each term's noisy trials, window by window."""
    from eea.cycle.metrics import rolling_mean_fitness
    from eea.rollout import NumpyEngine

    engine, steps, starts = NumpyEngine(1), 400, (0, 20, 50, 100, 200, 380)
    truth = spec.simulator(problem.robot)
    for name in terms:
        noisy = SimulatedTarget(problem.robot, dataclasses.replace(spec, noise=TERMS[name]), engine)
        rows = []
        for c in controllers:
            trial = noisy.trial(c, steps)
            a = trial.sensors
            given = a[None] if replay else None
            q0 = trial.start[None] if start == "recorded" and trial.start is not None else None
            b = engine.rollout(problem.robot, truth, c[None], steps, start=q0, inputs=given).sensors
            rows.append(
                [float(rolling_mean_fitness(a[None, s : s + 20], b[None, :, s : s + 20], 20, 5)[0])
                 for s in starts]
            )  # fmt: skip
        print(name, dict(zip(starts, np.round(np.mean(rows, axis=0), 4).tolist())), flush=True)


if __name__ == "__main__":
    main()
