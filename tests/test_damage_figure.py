"""The damage figure's curves: every run at every trial count, a fall and no champion alike."""

from __future__ import annotations

import pytest

from tests.helpers import experiment


def _pass(trials: int, walk: float, best: float) -> dict:
    return {"trials": trials, "champion_damaged_walk": walk, "best_target_distance": best}


def test_a_run_with_no_champion_after_the_change_walks_nothing_and_stays_in_the_mean():
    nan = float("nan")
    check = {
        "g/a_s1": {  # every trial after the change fell until its seventh: no champion
            "after_trial": 2,
            "passes": [
                _pass(1, nan, nan),
                _pass(3, nan, 1.0),
                _pass(5, nan, 1.0),
                _pass(7, 3.0, 1.0),
            ],
        },
        "g/b_s1": {
            "after_trial": 2,
            "passes": [
                _pass(1, nan, 2.0),
                _pass(3, 1.5, 2.0),
                _pass(5, 2.5, 2.0),
                _pass(7, 2.5, 2.0),
            ],
        },
    }
    curves = experiment("damage_figure").curves(check)["g"]
    assert curves[1] == [2.0]  # before the change a run with no champion yet counts nothing
    assert curves[2] == [2.0]
    for t in (3, 4, 5, 6):  # after it, no champion walks 0: both runs at every count
        assert len(curves[t]) == 2
    assert curves[3] == [0.0, 1.5] and curves[6] == [0.0, 2.5]
    assert curves[7] == pytest.approx([3.0, 2.5])
