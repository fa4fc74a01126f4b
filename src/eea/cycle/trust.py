"""When the cycle trusts its estimate (``[exploration] trust_misfit``).

A trusted pass explores in the estimate alone instead of the ensemble
(`eea.cycle.exploration.explore_pass`). What decides is the new estimate's own fit: its
estimation fitness over every recorded trial (1 - misfit). An exact estimate of a
deterministic target reproduces every sensor series (misfit 1e-9-1e-13 on the
benchmark's Ant and Go1-sized robot from their second or third trial); a close one does
not (the quadruped's never better than 4e-7), and the ensemble stays. No walk is
compared: a chaotic gait can miss its prediction by 6% in an estimate exact to 1e-8,
and a close estimate can replay old walks, even their whole paths, to 1e-5 while new
gaits miss by 2-9% (docs/spec.md §12).
"""

from __future__ import annotations

from eea.cycle.problem import Problem
from eea.cycle.state import CycleState


def trusts(problem: Problem, state: CycleState) -> bool:
    """Whether the pass after ``state`` explores in the estimate alone.

    Trusted where the last estimation's misfit, 1 - its fitness, is at most
    ``[exploration] trust_misfit``; 0 never trusts.
    """
    bound = problem.config.exploration.trust_misfit
    return bound > 0 and 1.0 - state.last_fitness <= bound
