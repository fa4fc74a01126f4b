"""Each parameter's spread: narrow where the recordings pin it, wide where they cannot."""

from __future__ import annotations

import numpy as np
import pytest

from eea.cycle.uncertainty import MASS_POINTS, parameter_spreads, profile_sd
from eea.robot.simparams import paper_space


def test_profile_sd_hand_values():
    v = np.array([0.0, 1.0, 2.0, 3.0])
    assert profile_sd(v, np.array([1.0, 1.0, 1.0, 1.0]), 1.0, 1e-4) == pytest.approx(
        np.sqrt((1 + 0 + 1 + 4) / 4)
    )  # flat: every value is consistent
    assert profile_sd(v, np.array([0.5, 1.0, 0.5, 0.2]), 1.0, 1e-4) == 0.0  # pinned
    assert profile_sd(v, np.array([0.9, 1.0, 0.99995, 0.2]), 1.0, 1e-4) == pytest.approx(
        np.sqrt(0.5)
    )  # 1 and 2 within the tolerance


def test_a_parameter_the_data_cannot_see_gets_a_wide_spread(robot):
    space = paper_space(robot, 3.0, 20)
    truth = space.encode(space.join(np.full(9, 1.5), np.arange(8) + 3))[0]

    def evaluate(genomes):
        # the "recordings" see every lag exactly and mass 2 (gene 1) sharply, but mass 1
        # (gene 0) not at all: it never enters the fitness
        inc, lags = space.split(space.decode(genomes))
        f = 1.0 - 0.01 * np.abs(lags - (np.arange(8) + 3)).sum(1) - 0.1 * np.abs(inc[:, 1] - 1.5)
        return f, np.zeros(len(genomes), bool)

    sd, evaluations = parameter_spreads(evaluate, truth, space, 1e-4)
    assert evaluations == 1 + 9 * MASS_POINTS + 8 * 21
    grid = np.linspace(0, 3, MASS_POINTS)
    assert sd[0] == pytest.approx(np.sqrt(np.mean((grid - 1.5) ** 2)))  # the whole range
    assert sd[0] > 0.8
    assert sd[1] == 0.0  # pinned mass
    np.testing.assert_array_equal(sd[9:], 0.0)  # pinned lags
    assert sd[2] > 0.8  # masses 3-9 are unseen too


def test_runs_write_a_spread_for_every_parameter(tmp_path):
    from eea.cli import main
    from eea.runs.store import read_passes

    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[run]\npasses = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
        "steps = 40\n[estimation]\npopulation = 8\ngenerations = 2\n"
    )
    assert main(["run", "--out", str(tmp_path / "r"), "--config", str(cfg), "--quiet"]) == 0
    for row in read_passes(tmp_path / "r"):
        sds = [row[f"mass_increase_{b}_sd"] for b in range(1, 10)]
        sds += [row[f"lag_{j}_sd"] for j in range(1, 9)]
        assert all(0 <= x <= 20 for x in sds)
        assert row["spread_evaluations"] == 1 + 9 * MASS_POINTS + 8 * 21
