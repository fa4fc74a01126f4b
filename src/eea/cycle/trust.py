"""When the cycle trusts its estimate (``[exploration] trust_tolerance``, ``trust_check``).

A trusted pass explores in the estimate alone instead of the ensemble
(`eea.cycle.exploration.explore_pass`). ``trust_tolerance`` 0 never trusts; otherwise
``trust_check`` decides, by the estimate's own fit or by a walk on the target that came
true in simulation, |target - sim| <= tolerance * |sim| (`miss`):

- ``fit`` (the default since eea 0.18): no walk; the new estimate's estimation fitness
  over every recorded trial (1 - misfit): trusted where the misfit is at most
  ``trust_misfit`` (1e-8), which an exact estimate of a deterministic target reaches
  (every sensor series reproduced to 1e-8 on average) and a close one does not.
  Measured on the benchmark's kept runs: the Ant's and the Go1-sized robot's estimates
  reach 1e-9-1e-13 from their second or third trial, the quadruped's never better than
  4e-7, whose estimates replay old trials' distances and paths to 1e-5 while the next
  trial's controller misses its walk in them by 2-9%.
- ``last`` (the default before eea 0.18): the last trial, against the simulator it was
  explored in (the estimate before that trial's estimation).
- ``replay``: every trial so far, each controller run again for the whole trial in the
  new estimate, the simulator the next pass explores in; the smallest of their misses.
  On a robot whose gaits amplify the smallest difference (the Ant: a trial can miss by 6%
  where the estimate is within 3e-7 of the truth), the last trial's miss says more about
  its gait than about the estimate, while one of the earlier, steadier walks is replayed
  to 1e-6 once the estimate is the truth.
- ``path``: as ``replay``, but a trial counts as replayed only where its whole
  centre-of-mass path comes true: the largest distance between the replayed and the
  recorded centre of mass over the trial, as a share of the replayed walk's distance
  (`path_miss`). One number, the walk's distance, can come true by chance in an estimate
  that is close but not exact (the quadruped: an old trial replayed to 7e-5 while the
  trusted passes' own trials missed by 4-20%); a path of a thousand states cannot.
"""

from __future__ import annotations

import math

import numpy as np

from eea.cycle.metrics import forward_distance, miss
from eea.cycle.problem import Problem
from eea.cycle.scoring import start_poses
from eea.cycle.state import CycleState
from eea.cycle.trial import Recording
from eea.rollout import Engine


def replays(problem: Problem) -> bool:
    """Whether the trust rule replays the trials (``trust_check`` ``replay`` or ``path``)."""
    exp = problem.config.exploration
    return exp.trust_tolerance > 0 and exp.trust_check in ("replay", "path")


def trusts(problem: Problem, state: CycleState) -> bool:
    """Whether the pass after ``state`` explores in the estimate alone.

    ``[exploration] trust_tolerance`` 0 never trusts; otherwise the ``trust_check``
    rule decides on what the last pass left in ``state``: its trial's miss (``last``),
    its smallest replay miss (``replay``, ``path``) or its estimation misfit (``fit``).
    """
    exp = problem.config.exploration
    if exp.trust_tolerance <= 0:
        return False
    if exp.trust_check == "fit":
        return 1.0 - state.last_fitness <= exp.trust_misfit
    return (state.replay_miss if replays(problem) else state.last_gap) <= exp.trust_tolerance


def path_miss(target: np.ndarray, sim: np.ndarray, forward: tuple[int, float]) -> float:
    """How far a replayed path strays from the recorded one, as a share of its walk.

    Args:
        target: (steps + 1, 3) the recorded centre-of-mass path.
        sim: (steps + 1, 3) the replayed one.
        forward: (axis, sign) of the forward direction.

    Returns:
        max_t |target_t - sim_t| / |sim distance| (the Euclidean distance of the two
        centres of mass at each state t): 0 for the same path, inf where the replayed
        walk went nowhere and the paths differ.
    """
    stray = float(np.linalg.norm(target - sim, axis=-1).max())
    if stray == 0:
        return 0.0
    walked = abs(float(forward_distance(sim, forward)))
    return stray / walked if walked != 0 else math.inf


def replay_misses(
    problem: Problem, engine: Engine, recordings: list[Recording], genome: np.ndarray
) -> np.ndarray:
    """Each trial's miss when its controller walks again in the estimate ``genome``: (c,).

    Every recorded controller runs closed loop for ``[exploration] steps`` in the
    estimate's simulator, from where the estimation starts its rollouts of that trial
    (`start_poses`: its recorded start pose, or the keyframe), and its forward distance
    is compared with the trial's (`miss`), or with ``trust_check = "path"`` its whole
    centre-of-mass path (`path_miss`); NaN for a trial whose target measured no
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
    path = problem.config.exploration.trust_check == "path"

    def one(i: int, r: Recording) -> float:
        if r.com is None or not math.isfinite(r.distance):
            return math.nan
        if path:
            return path_miss(r.com, walks.com[i], r.forward)
        return miss(r.distance, float(forward_distance(walks.com[i], r.forward)))

    return np.array([one(i, r) for i, r in enumerate(recordings)])


def smallest_miss(misses: np.ndarray) -> float:
    """The smallest finite miss, inf where there is none."""
    finite = misses[np.isfinite(misses)]
    return float(finite.min()) if finite.size else math.inf
