"""When the cycle trusts its estimate (``[exploration] trust_tolerance``, ``trust_check``).

A trusted pass explores in the estimate alone instead of the ensemble
(`eea.cycle.exploration.explore_pass`). The estimate is trusted where a whole walk on the
target came true in simulation: |target - sim| <= tolerance * |sim| (`miss`). Which walk:

- ``last`` (the default): the last trial, against the simulator it was explored in (the
  estimate before that trial's estimation).
- ``replay``: every trial so far, each controller run again for the whole trial in the
  new estimate, the simulator the next pass explores in; the smallest of their misses.
  On a robot whose gaits amplify the smallest difference (the Ant: a trial can miss by 6%
  where the estimate is within 3e-7 of the truth), the last trial's miss says more about
  its gait than about the estimate, while one of the earlier, steadier walks is replayed
  to 1e-6 once the estimate is the truth.
"""

from __future__ import annotations

import math

import numpy as np

from eea.cycle.metrics import forward_distance, miss
from eea.cycle.problem import Problem
from eea.cycle.scoring import start_poses
from eea.cycle.trial import Recording
from eea.rollout import Engine


def replays(problem: Problem) -> bool:
    """Whether the trust rule replays the trials (``trust_check = "replay"``, tolerance > 0)."""
    exp = problem.config.exploration
    return exp.trust_tolerance > 0 and exp.trust_check == "replay"


def replay_misses(
    problem: Problem, engine: Engine, recordings: list[Recording], genome: np.ndarray
) -> np.ndarray:
    """Each trial's miss when its controller walks again in the estimate ``genome``: (c,).

    Every recorded controller runs closed loop for ``[exploration] steps`` in the
    estimate's simulator, from where the estimation starts its rollouts of that trial
    (`start_poses`: its recorded start pose, or the keyframe), and its forward distance
    is compared with the trial's (`miss`); NaN for a trial whose target measured no
    distance. With ``[[estimation.trial_parameters]]`` the estimate's shared values are
    used (what the next pass explores in).

    Args:
        problem: the configuration resolved on its robot.
        engine: the rollout engine.
        recordings: the c target trials so far.
        genome: (genes,) the estimate.
    """
    if not recordings:
        return np.zeros(0)
    robot, c = problem.robot, len(recordings)
    controllers = np.stack([r.controller for r in recordings])  # (c, weights)
    simulators = problem.space.simulators(genome).repeat(c)
    walks = engine.rollout(
        robot,
        simulators,
        controllers,
        problem.config.exploration.steps,
        start=start_poses(problem, recordings),
    )
    return np.array(
        [
            miss(r.distance, float(forward_distance(walks.com[i], r.forward)))
            if math.isfinite(r.distance)
            else math.nan
            for i, r in enumerate(recordings)
        ]
    )


def smallest_miss(misses: np.ndarray) -> float:
    """The smallest finite miss, inf where there is none."""
    finite = misses[np.isfinite(misses)]
    return float(finite.min()) if finite.size else math.inf
