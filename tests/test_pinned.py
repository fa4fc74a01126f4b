"""Pinned values of a short run: the paper's algorithm on the built-in quadruped keeps them.

Recorded at eea 0.2 (commit 3f88aae, servo defaults kp 80 / 30 N m) with the compiled
engine; since eea 0.6 (whose default estimator is the multistart search) they are the
values of ``--preset paper``, the paper's algorithm as published. A change that alters
them alters every published number: it belongs in its own commit with a republication
(docs/results), and updates this table; a refactor must leave them bit for bit as they are.
"""

from __future__ import annotations

import csv

import pytest

from eea.cli import main
from eea.rollout import load_error

CONFIG = (
    '[run]\npasses = 2\nseed = 21\nthreads = 1\nengine = "c"\n[exploration]\n'
    "population = 8\ngenerations = 2\nsteps = 60\n[estimation]\npopulation = 8\n"
    "generations = 2\n"
)
PINNED = [
    {
        "sim_distance": "0.2054334856141538",
        "target_distance": "0.20951450548093864",
        "estimation_fitness": "0.8840053699032674",
        "mass_increase_1": "2.985801226308184",
        "mass_increase_2": "2.131647016691935",
        "mass_increase_3": "1.668121060705991",
        "mass_increase_4": "1.6393724291140424",
        "mass_increase_5": "2.9729765935182657",
        "mass_increase_6": "2.1399691634004303",
        "mass_increase_7": "2.262400407276827",
        "mass_increase_8": "1.5531107270054567",
        "mass_increase_9": "0.6983649257323721",
        "lag_1": "9",
        "lag_2": "8",
        "lag_3": "0",
        "lag_4": "18",
        "lag_5": "13",
        "lag_6": "19",
        "lag_7": "18",
        "lag_8": "13",
    },
    {
        "sim_distance": "0.02799528910008986",
        "target_distance": "-0.0029722854056987956",
        "estimation_fitness": "0.9258798694243374",
        "mass_increase_1": "1.1569709975716864",
        "mass_increase_2": "0.34288373059310717",
        "mass_increase_3": "1.3562670693508592",
        "mass_increase_4": "1.266826069253425",
        "mass_increase_5": "0.8295390218819996",
        "mass_increase_6": "0.04938514680322936",
        "mass_increase_7": "1.3309025987409973",
        "mass_increase_8": "0.5700094968726385",
        "mass_increase_9": "1.4065021110336176",
        "lag_1": "15",
        "lag_2": "8",
        "lag_3": "18",
        "lag_4": "5",
        "lag_5": "6",
        "lag_6": "7",
        "lag_7": "9",
        "lag_8": "19",
    },
]


@pytest.mark.skipif(bool(load_error()), reason=f"pinned on the compiled engine: {load_error()}")
def test_a_short_default_run_keeps_its_pinned_values(tmp_path):
    (tmp_path / "c.toml").write_text(CONFIG)
    out = tmp_path / "run"
    args = ["--config", str(tmp_path / "c.toml"), "--preset", "paper", "--quiet"]
    assert main(["run", "--out", str(out), *args]) == 0
    with open(out / "passes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [{k: row[k] for k in PINNED[0]} for row in rows] == PINNED
