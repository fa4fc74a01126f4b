"""The damage runs' baselines at equal trials after the change (issue "Damage recovery").

For each damage target file (one ``[[target.events]]`` change) and after n = 1..N target
trials after the change:

* **oracle, best of n**: explorations in the damaged truth itself (the target's simulator
  as it is after the change, its robot with the stuck sensor where one sticks), each
  tried on the damaged target (`eea.study.baselines.oracle`);
* **domain randomisation, best of n**: its controllers (evolved over prior simulators,
  the same for every target: `randomised_controller`), each tried on the damaged target;
* **the EEA from scratch, best after n**: a fresh run (eea's defaults at the
  configuration given, no change check) on a target damaged from its first trial: the
  event's value as a ``[[target.parameters]]`` value (not for a stuck sensor, which only
  an event can express); its champion after n passes (passes.csv). Where the damaged value
  lies outside its declared unknown's range (the Go1's ice, 0.3, under a declared [0.4,
  1.2]), the fresh run's configuration (a copy under OUT) widens that range to take in the
  diagnosis library's (friction [0.1, 1.5]), as a user would who knew the floor had changed.

The intact champion kept (no adaptation) and the EEA with the change check are read from
`damage_check.py`'s results. Everything is resumable: results go to FILE as each target's
finish, and runs are ordinary run directories under OUT.

    python examples/experiments/damage_baselines.py --out FILE.json --runs OUT \
        --config FILE.toml --trials 7 TARGET.toml ...
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from eea.cli import main as eea
from eea.config import load_config
from eea.cycle.diagnosis import FRICTION_RANGE, GAIN_RANGE, LENGTH_RANGE
from eea.cycle.problem import Problem
from eea.robot.parameters import ENTITY
from eea.rollout import make_engine
from eea.runs.events import STUCK, happened, stuck_sensors
from eea.runs.store import read_passes
from eea.runs.targets import SimulatedTarget, load_target
from eea.study.baselines import oracle, randomised_controller

AFTER = 10**6
"""The trial number the damaged target's trials start from: past every event."""


def _damaged(problem: Problem, path: Path) -> SimulatedTarget:
    target = SimulatedTarget(problem.robot, load_target(str(path)), make_engine("auto", 1))
    target.trials = AFTER
    return target


LIBRARY = {
    "geom_friction": FRICTION_RANGE,
    "actuator_gain": GAIN_RANGE,
    "body_length": LENGTH_RANGE,
}
"""The diagnosis library's range of each damage kind it has."""


def _widened(config: Path, kind: str, name: str, value: float, runs: Path) -> Path:
    """``config``, or a copy under ``runs`` whose unknown ``kind`` of ``name`` takes ``value``.

    The copy's range is the union of the declared one and the diagnosis library's (its
    ``mjcf`` made absolute, as the copy lives elsewhere).
    """
    text = config.read_text()
    blocks = text.split("[[estimation.parameters]]")
    for i, block in enumerate(blocks[1:], 1):
        found = re.search(r"range\s*=\s*\[([^,\]]+),([^\]]+)\]", block)
        same = re.search(rf'kind\s*=\s*"{kind}"', block) and re.search(
            rf'{ENTITY[kind]}\s*=\s*"{re.escape(name)}"', block
        )  # the event's own unknown: another actuator's gain is not it
        if not same or found is None:
            continue
        lo, hi = float(found.group(1)), float(found.group(2))
        if lo <= value <= hi:
            return config
        wide = (min(lo, LIBRARY[kind][0], value), max(hi, LIBRARY[kind][1], value))
        blocks[i] = block.replace(found.group(0), f"range = [{wide[0]!r}, {wide[1]!r}]")
        break
    else:
        return config
    text = "[[estimation.parameters]]".join(blocks)
    mjcf = re.search(r'mjcf\s*=\s*"([^"]+)".*', text)  # the line, its comment included
    if mjcf is not None:
        where = (config.parent / mjcf.group(1)).resolve()
        text = text.replace(mjcf.group(0), f'mjcf = "{where}"')
    out = runs / f"{config.stem}_{kind}_{value:g}.toml"
    out.write_text(text)
    return out


def _from_scratch(path: Path, config: Path, runs: Path, trials: int) -> list[float] | None:
    """The champion after each pass of a fresh run on the target damaged from trial 1."""
    spec = load_target(str(path))
    event = min(spec.events, key=lambda e: e.after)
    if event.kind == STUCK:
        return None
    text = path.read_text().split("[[target.events]]")[0] + (
        f'[[target.parameters]]\nkind = "{event.kind}"\n'
        f'{ENTITY[event.kind]} = "{event.name}"\nvalue = {event.value!r}\n'
    )
    out = runs / f"{path.stem}_scratch"
    file = runs / f"{path.stem}_scratch.toml"
    runs.mkdir(parents=True, exist_ok=True)
    file.write_text(text)
    config = _widened(config, event.kind, event.name, float(event.value), runs)
    if not (out / "passes.csv").exists() or len(read_passes(out)) < trials:
        args = ["--target", str(file), "--seed", "1", "--threads", "1", "--quiet"]
        if out.exists():
            eea(["resume", str(out), "--passes", str(trials), "--quiet"])
        else:
            eea(["run", "--out", str(out), "--config", str(config), "--passes", str(trials), *args])
    return [float(r["best_target_distance"]) for r in read_passes(out)[:trials]]


def main() -> None:
    """Measure what is missing, then print the means after each n."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--runs", required=True, help="folder of the from-scratch runs")
    parser.add_argument("--config", required=True)
    parser.add_argument("--trials", type=int, default=7)
    parser.add_argument("targets", nargs="+")
    args = parser.parse_args()
    path = Path(args.out)
    results = json.loads(path.read_text()) if path.exists() else {}
    config = load_config(args.config).replace("run", seed=1, threads=1)
    config = config.replace("baselines", best_of=args.trials)
    problem = Problem.build(config)
    engine = make_engine("auto", 1)
    randomised = results.get("_domain_randomisation_controllers")
    if randomised is None:
        randomised = [
            randomised_controller(problem, engine, k)[0].tolist() for k in range(args.trials)
        ]
        results["_domain_randomisation_controllers"] = randomised
        path.write_text(json.dumps(results))
    for file in map(Path, args.targets):
        if file.stem in results:
            continue
        target = _damaged(problem, file)
        truth = target.spec.simulator(target.robot, AFTER)
        events = happened(target.spec.events, AFTER)
        robot = target.robot.with_stuck(stuck_sensors(target.robot, events, file.stem))
        damaged = replace(problem, robot=robot)
        walks = oracle(damaged, engine, truth, _damaged(problem, file))["target_distances"]
        dr = [
            _damaged(problem, file).trial(np.asarray(c), config.exploration.steps).walked
            for c in randomised
        ]
        scratch = _from_scratch(file, Path(args.config), Path(args.runs), args.trials)
        results[file.stem] = {"oracle": walks, "domain_randomisation": dr, "from_scratch": scratch}
        path.write_text(json.dumps(results))
    print("| target | oracle, best of 1 / 3 / 7 | domain randomisation | EEA from scratch |")
    print("|---|---|---|---|")
    for name, v in sorted((k, v) for k, v in results.items() if not k.startswith("_")):

        def best(xs, n):
            xs = [x for x in xs[:n] if x == x]
            return f"{max(xs):.2f}" if xs else "fell"

        cells = [
            " / ".join(best(v[m], n) for n in (1, 3, 7)) for m in ("oracle", "domain_randomisation")
        ]
        s = v["from_scratch"]
        cells.append(" / ".join(f"{s[min(n, len(s)) - 1]:.2f}" for n in (1, 3, 7)) if s else "-")
        print(f"| {name} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
