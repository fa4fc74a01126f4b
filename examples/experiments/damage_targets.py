"""Damage targets for any robot: targets drawn from its prior, each with one change mid-run.

For each of the first ``--targets`` targets drawn from the configuration's prior
(`eea.study.random_targets.draw_targets`, the random-targets benchmark's ``random_SEED_k``)
and each damage kind, a target file with one ``[[target.events]]`` change after trial
``--after`` (docs/results/measurements/damage/, issue "Damage recovery"):

* ``dead``: the actuator's gain 0; ``weak``: 0.5 (``--actuator``);
* ``short``: the end segment at half its length (``--body``, ``body_length`` 0.5);
* ``stuck``: the touch sensor stuck at 1 (``--sensor``);
* ``icy``: every contact's friction 0.3 (the floor; a change of the environment).

    python examples/experiments/damage_targets.py --out DIR --targets 3 \
        --actuator knee_back --body lower_back --sensor T2            # the quadruped's
    python examples/experiments/damage_targets.py --out DIR --config examples/robots/go1/go1.toml \
        --actuator RL_calf --body RL_calf --sensor T4
"""

from __future__ import annotations

import argparse
from pathlib import Path

from eea.config import Config, load_config
from eea.cycle.problem import Problem
from eea.runs.events import STUCK, Event
from eea.study.random_targets import draw_targets

KINDS = ("dead", "weak", "short", "stuck", "icy")


def events(after: int, actuator: str, body: str, sensor: str) -> dict[str, Event]:
    """The change of each damage kind (`KINDS`)."""
    return {
        "dead": Event(after, "actuator_gain", actuator, 0.0),
        "weak": Event(after, "actuator_gain", actuator, 0.5),
        "short": Event(after, "body_length", body, 0.5),
        "stuck": Event(after, STUCK, sensor, 1.0),
        "icy": Event(after, "geom_friction", "*", 0.3),
    }


def main() -> None:
    """Write the target files."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", help="the robot's configuration (default: the quadruped)")
    parser.add_argument("--targets", type=int, default=3)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--after", type=int, default=4)
    parser.add_argument("--actuator", default="knee_back")
    parser.add_argument("--body", default="lower_back")
    parser.add_argument("--sensor", default="T2")
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    args = parser.parse_args()
    config = load_config(args.config) if args.config else Config()
    problem = Problem.build(config)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    change = events(args.after, args.actuator, args.body, args.sensor)
    for k, spec in enumerate(draw_targets(problem, args.targets, args.seed)):
        text = spec.to_toml()
        for kind in args.kinds:
            (out / f"{kind}_{k:03d}.toml").write_text(f"{text}\n{change[kind].table().rstrip()}\n")
            print(out / f"{kind}_{k:03d}.toml")


if __name__ == "__main__":
    main()
