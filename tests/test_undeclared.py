"""The target family ``undeclared``: sparse targets with differences nobody declared."""

from __future__ import annotations

import numpy as np

from eea.config import Config
from eea.cycle.problem import Problem
from eea.study.families import FAMILIES
from eea.study.random_targets import draw_sparse_targets
from eea.study.undeclared import LIBRARY, UNDECLARED_CHANGED, draw_undeclared_targets


def test_each_target_is_its_sparse_twin_with_library_differences_on_top():
    problem = Problem.build(Config())
    model = problem.robot.model
    drawn = draw_undeclared_targets(problem, 12, 2026)
    assert FAMILIES["undeclared"] is draw_undeclared_targets
    assert [t.name for t in drawn][:2] == ["undeclared_2026_000", "undeclared_2026_001"]
    for target, twin in zip(drawn, draw_sparse_targets(problem, 12, 2026)):
        assert target.parameters == twin.parameters and not twin.changes
        low, high = UNDECLARED_CHANGED
        assert low <= len(target.changes) <= high
        assert len({c.kind for c in target.changes}) == len(target.changes)
        for change in target.changes:
            lo, hi, factor = LIBRARY[change.kind]
            value = change.value[0]
            if change.kind == "servo_kp":
                value /= 80.0  # the quadruped's servos' kp
            elif change.kind == "servo_kv":
                value /= 5.0
            assert lo <= value <= hi, change
        # the target is a robot of its own, with exactly these changes
        assert target.robot_of(problem.robot).model is not model
    kinds = {c.kind for t in drawn for c in t.changes}
    assert kinds == set(LIBRARY)  # every kind drawn somewhere in 12
    again = draw_undeclared_targets(problem, 3, 2026)  # target k whatever n
    assert [t.changes for t in again] == [t.changes for t in drawn[:3]]
    other = draw_undeclared_targets(problem, 3, 7)
    assert [t.changes for t in other] != [t.changes for t in again]
    assert np.isfinite([c.value[0] for t in drawn for c in t.changes]).all()
