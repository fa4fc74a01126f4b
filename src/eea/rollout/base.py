"""What every rollout engine shares: the result, the protocol, the sensor convention.

A rollout runs one (simulator, controller) pair for ``steps`` control steps from the
robot's start keyframe and records what the controller received and where the robot
went. The general rule for any robot's inputs is in `eea.robot.wiring`; for the quadruped it
reads as follows.

What the controller sees at control step t (the sensor convention, identical on the
target and in every candidate simulator, whatever the engine or the batch):

* angles A1-A4: the hip angles of the current state s_t, divided by pi/4 and clipped to
  [-1, 1] (the joint range; MuJoCo's soft limits can be overshot for a moment);
* touch T1-T4: 1 where the lower leg's touch sensor reads a positive contact force, as
  computed by MuJoCo during the previous physics step (state s_{t-1} with the previous
  motor commands); at t = 0 it is computed from the initial state with zero commands.
  (MuJoCo computes contact forces late in a step, so a controller running inside the
  step can only see the previous step's touch; this convention makes every engine agree.)

These raw values are then delayed by each sensor's lag (SPEC §3): the delivered value of
sensor j at step t is raw_j(t - L_j), or 0 for t < L_j. Delivered values feed the network
and are what the rollout records.

The centre of mass of the root's subtree (for the quadruped: all nine bodies, mass
weighted) is recorded for the states s_0 ... s_steps, so the path has ``steps + 1``
points. A rollout ends at its first state that is a fall (the health rule,
`eea.robot.health`): what follows it is held, as a stopped robot's.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from eea.robot.model import Robot
from eea.robot.simparams import SimParams


@dataclass(frozen=True)
class RolloutResult:
    """What a batch of rollouts produced.

    Attributes:
        sensors: (batch, steps, inputs) delivered (lagged) network inputs.
        com: (batch, steps + 1, 3) centre of mass of the robot, states s_0..s_steps.
        motors: (batch, steps, outputs) motor neuron outputs in [-1, 1].
        unstable: (batch,) True where the physics went non-finite or MuJoCo warned
            (such a rollout's series are not meaningful and must get the worst fitness).
        fell: (batch,) int, the first state s_t that was a fall (`eea.robot.health`), or
            -1 where none was. A rollout ends at its fall: its centre of mass stays at
            s_t's, its later sensors and motors are 0, and warnings after it do not count.
    """

    sensors: np.ndarray
    com: np.ndarray
    motors: np.ndarray
    unstable: np.ndarray
    fell: np.ndarray


@dataclass(frozen=True)
class Perturbation:
    """What a noisy target adds to one rollout (`NumpyEngine.rollout`'s ``perturb``).

    Every array is drawn beforehand (`eea.runs.target_noise`), so a rollout stays a pure
    function of its inputs. None leaves that part of the rollout as it is.

    The start pose's jitter is not here: the target draws it and passes the jittered
    positions as the rollout's ``start`` (and records them, as a real robot measures its
    start pose).

    Attributes:
        sensor_add: (steps, inputs) added to every delivered input that is not a touch
            input, the sum clipped to [-1, 1].
        touch_flip: (steps, inputs) True where a delivered touch input reads the opposite
            (1 - value); False everywhere else.
        motor_add: (steps, outputs) added to each motor neuron's value before it becomes a
            command, the sum clipped to [-1, 1] (the recorded motors stay the network's).

    A damaged robot's stuck sensor is the robot's (`Robot.stuck`), not noise: it holds after
    these terms, in both engines.
    """

    sensor_add: np.ndarray | None = None
    touch_flip: np.ndarray | None = None
    motor_add: np.ndarray | None = None


class Engine(Protocol):
    """Anything that runs batched closed-loop rollouts with the convention above."""

    name: str
    threads: int

    def rollout(
        self,
        robot: Robot,
        params: SimParams,
        controllers: np.ndarray,
        steps: int,
        start: np.ndarray | None = None,
        inputs: np.ndarray | None = None,
    ) -> RolloutResult:
        """Run ``len(params)`` rollouts; ``controllers`` is (batch, robot.shape.weights).

        ``start`` (batch, nq), where given, holds the positions each rollout starts from
        instead of the start keyframe's (the keyframe's velocities kept). ``inputs``
        (batch, >= steps, inputs), where given, is what each network reads instead of
        what its simulator delivers (a replay); the result still holds the delivered.
        """
        ...


def apply_lags(raw: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Delay each sensor series by its lag (SPEC §3).

    Args:
        raw: (batch, steps, n) raw sensor values.
        lags: (batch, n) non-negative integer lags.

    Returns:
        (batch, steps, n) delivered values: ``raw[b, t - L, j]`` for ``t >= L``, else 0.
    """
    b, steps, n = raw.shape
    t = np.arange(steps)[None, :, None] - np.asarray(lags)[:, None, :]
    gathered = np.take_along_axis(raw, np.clip(t, 0, None), axis=1)
    return np.where(t >= 0, gathered, 0.0)


def default_threads() -> int:
    """Every core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_batch(robot: Robot, params: SimParams, controllers: np.ndarray) -> np.ndarray:
    """The controllers as a C-contiguous (batch, weights) float64 array matching ``params``.

    Raises:
        ValueError: where the simulators or the controllers do not fit the robot.
    """
    params.check(robot)
    w = robot.shape.weights
    c = np.ascontiguousarray(np.atleast_2d(controllers), dtype=np.float64)
    if c.shape != (len(params), w):
        raise ValueError(
            f"{len(params)} simulators need ({len(params)}, {w}) controllers, got {c.shape}"
        )
    return c


def check_start(robot: Robot, batch: int, start: np.ndarray | None) -> np.ndarray | None:
    """The start poses as a C-contiguous (batch, nq) float64 array, or None for the keyframe.

    Raises:
        ValueError: for another shape or a value that is not finite.
    """
    if start is None:
        return None
    q0 = np.ascontiguousarray(start, dtype=np.float64)
    nq = robot.model.nq
    if q0.shape != (batch, nq):
        raise ValueError(f"{batch} rollouts need ({batch}, {nq}) start poses, got {q0.shape}")
    if not np.isfinite(q0).all():
        raise ValueError("a start pose holds a NaN or infinite value")
    return q0


def check_inputs(
    robot: Robot, batch: int, steps: int, inputs: np.ndarray | None
) -> np.ndarray | None:
    """Replayed network inputs as a C-contiguous (batch, T >= steps, inputs) float64 array.

    Raises:
        ValueError: for another shape, fewer than ``steps`` steps or a value that is not
            finite.
    """
    if inputs is None:
        return None
    x = np.ascontiguousarray(inputs, dtype=np.float64)
    n_in = robot.shape.inputs
    if x.ndim != 3 or x.shape[0] != batch or x.shape[2] != n_in or x.shape[1] < steps:
        raise ValueError(
            f"{batch} rollouts of {steps} steps need ({batch}, >= {steps}, {n_in}) replayed "
            f"inputs, got {x.shape}"
        )
    if not np.isfinite(x).all():
        raise ValueError("a replayed input holds a NaN or infinite value")
    return x
