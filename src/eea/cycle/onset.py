"""Where a detected change began: which of the pass's own trials came before it.

The change check (`eea.cycle.change`) retries the champion at a pass's end, after the
pass's own controller was tried. When the retest finds a change, the pass's own trial
lies between the last trial known to be from before (the champion's reference) and the
retest known to be after: it may be from either side. Counting a trial of the intact
robot as one of the damaged robot pulls the estimation between two robots and lets an
intact walk become the champion after the change, whose retest then raises the same
change a second time.

The diagnosis (`eea.cycle.diagnosis`), made from the retest alone, says what changed;
the pass's own trial is from before the change where the estimate before it reproduces
that trial better than the estimate with the diagnosed change does (`changed_fit`),
else from after (the check's placement, as before). Only a convincing diagnosis decides:
one that reproduces the retest within the estimation's ``uncertainty_tolerance`` of how
well the estimate reproduces the trials it was fitted to (a poor estimate names a wrong
change, and its fits say nothing of the trial's side).
"""

from __future__ import annotations

import dataclasses

from eea.cycle.change import ChangeCheck
from eea.cycle.diagnosis import after_change, changed_fit, new_change
from eea.cycle.problem import Problem
from eea.cycle.state import CycleState
from eea.cycle.trial import Recording
from eea.rollout import Engine


def placed(
    problem: Problem,
    engine: Engine,
    state: CycleState,
    check: ChangeCheck,
    every: tuple[Recording, ...],
) -> ChangeCheck:
    """The pass's check with its change placed after the trials from before it.

    Args:
        problem: the run's problem.
        engine: the rollout engine.
        state: the cycle before the pass.
        check: the pass's change check (its retest the last of ``every``).
        every: every trial so far, the pass's included, trial 1 first.

    Returns:
        ``check``, or it with ``since`` at the retest where the estimate from before the
        change explains the trials between its reference and the retest better than the
        diagnosed change does.
    """
    if not new_change(check.found, check.since, state.change_at) or state.best_estimate is None:
        return check
    retest = len(every)
    _, before, diagnosis = after_change(problem, engine, state, check, every)
    window = problem.config.estimation.window
    between = [
        r
        for i, r in enumerate(every, 1)
        if check.since <= i < retest and i not in check.skipped and len(r.sensors) >= window
    ]
    earlier = [
        r
        for i, r in enumerate(every, 1)
        if state.since <= i < check.since and i not in check.skipped and len(r.sensors) >= window
    ]
    if diagnosis is None or before is None or not between or not earlier:
        return check
    fitted_to, _ = changed_fit(problem, engine, before, diagnosis, earlier)
    if not diagnosis.fitness >= fitted_to - problem.config.estimation.uncertainty_tolerance:
        return check
    unchanged, changed = changed_fit(problem, engine, before, diagnosis, between)
    return dataclasses.replace(check, since=retest) if unchanged > changed else check
