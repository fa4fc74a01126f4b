"""The Python API: a run of the cycle against a target class of your own.

    python examples/api.py

A target is anything with a ``trials`` counter and ``trial(controller, steps) ->
Recording``: here the development robot of examples/targets/dev.toml behind a touch
sensor that misreads 1% of its samples, as a real one might. Small settings: seconds.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from eea import (
    Problem,
    Recording,
    SimulatedTarget,
    load_config,
    load_target,
    make_engine,
    robot_for,
    run_cycle,
)


class FlakyTouchTarget:
    """A simulated robot whose touch sensors (T1-T4) misread 1% of their samples."""

    def __init__(self, inner: SimulatedTarget, seed: int = 0) -> None:
        self.inner = inner
        self.rng = np.random.default_rng(seed)
        self.trials = 0

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run one trial on the inner robot and corrupt its touch readings."""
        recording = self.inner.trial(controller, steps)
        sensors = recording.sensors.copy()
        flip = self.rng.random((steps, 4)) < 0.01
        sensors[:, :4] = np.where(flip, 1.0 - sensors[:, :4], sensors[:, :4])
        self.trials += 1
        return dataclasses.replace(recording, sensors=sensors)


def main() -> None:
    """Run 3 small passes and print what each found."""
    here = Path(__file__).parent
    config = load_config(here / "quick.toml").replace("run", passes=3, seed=5)
    config = config.replace("exploration", population=30, generations=8)  # seconds
    robot = robot_for(config)
    engine = make_engine("auto", threads=0)
    hidden = load_target(str(here / "targets" / "dev.toml"), config.estimation.max_lag)
    target = FlakyTouchTarget(SimulatedTarget(robot, hidden, engine))
    for record, _state in run_cycle(Problem.build(config, robot), engine, target):
        print(
            f"pass {record.index}: sim {record.sim_distance:.2f} m, target "
            f"{record.target_distance:.2f} m, lags {record.lags.tolist()} "
            f"(truth {hidden.lags.tolist()})"
        )


if __name__ == "__main__":
    main()
