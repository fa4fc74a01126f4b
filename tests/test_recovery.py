"""End to end: the algorithm recovers a hidden target's sensor lags."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.algorithm import run_cycle
from eea.cycle.problem import Problem
from eea.runs.targets import SimulatedTarget, TargetSpec

pytestmark = pytest.mark.slow  # real runs end to end


def test_recovers_hidden_touch_lags_within_one_step(robot, engine, tiny_config):
    # A hidden robot unlike Table 1: other lags, other (heavier) masses.
    truth = np.array([3, 12, 8, 17, 6, 14, 2, 9])
    spec = TargetSpec("test", np.array([6.0, 1.5, 2.2, 1.8, 2.5, 1.2, 2.0, 1.6, 2.9]), truth)
    # Budget: 4 passes; exploration 10 genomes x 2 generations of 100 steps; estimation
    # 50 genomes x 30 generations (4 target trials, about 2 s here). The mutation rate is
    # raised from the paper's 0.01 to 0.05: with the paper's rate, this small budget
    # gets stuck in about one run in three (measured over 15 seeds); with 0.05 all 15
    # recovered the touch lags within one step.
    config = tiny_config(
        run={"passes": 4, "seed": 0},
        exploration={"population": 10, "generations": 2, "steps": 100},
        estimation={"population": 50, "generations": 30},
        ga={"mutation_rate": 0.05},
    )
    target = SimulatedTarget(robot, spec, engine)
    records = [record for record, _ in run_cycle(Problem.build(config, robot), engine, target)]
    assert target.trials == 4
    lags = records[-1].lags
    assert np.abs(lags[:4] - truth[:4]).max() <= 1, lags
    assert np.abs(lags - truth).max() <= 2, lags  # the angle lags come close too
    assert records[-1].estimation.fitness > 0.95
