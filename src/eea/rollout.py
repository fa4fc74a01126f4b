"""Batched closed-loop rollouts: the hot loop, and the only module that steps MuJoCo.

A rollout runs one (simulator, controller) pair for ``steps`` control steps from the
standing start and records what the controller received and where the robot went.

What the controller sees at control step t (the sensor convention, identical on the
target and in every candidate simulator, whatever the batch):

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

The centre of mass of all nine bodies (mass weighted) is recorded for the states
s_0 ... s_steps, so the path has ``steps + 1`` points.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np
from mujoco.batch import Batch

from eea.controller import N_HIDDEN, network_step, unpack
from eea.robot import ANGLE_SCALE, N_SENSORS, N_TOUCH, Robot
from eea.simparams import SimParams, scaled_inertia


@dataclass(frozen=True)
class RolloutResult:
    """What a batch of rollouts produced.

    Attributes:
        sensors: (batch, steps, 8) delivered (lagged) sensor values.
        com: (batch, steps + 1, 3) centre of mass of the nine bodies, states s_0..s_steps.
        motors: (batch, steps, 8) motor neuron outputs in [-1, 1] (desired angle / (pi/4)).
        unstable: (batch,) True where the physics went non-finite or MuJoCo warned
            (such a rollout's series are not meaningful and must get the worst fitness).
    """

    sensors: np.ndarray
    com: np.ndarray
    motors: np.ndarray
    unstable: np.ndarray


class Engine(Protocol):
    """Anything that runs batched closed-loop rollouts with the convention above."""

    name: str
    threads: int

    def rollout(
        self, robot: Robot, params: SimParams, controllers: np.ndarray, steps: int
    ) -> RolloutResult:
        """Run ``len(params)`` rollouts; ``controllers`` is (batch, 68)."""
        ...


def apply_lags(raw: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Delay each sensor series by its lag (SPEC §3).

    Args:
        raw: (batch, steps, 8) raw sensor values.
        lags: (batch, 8) non-negative integer lags.

    Returns:
        (batch, steps, 8) delivered values: ``raw[b, t - L, j]`` for ``t >= L``, else 0.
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


class NumpyEngine:
    """The reference engine: `mujoco.batch.Batch` steps the physics, NumPy the network.

    Args:
        threads: physics threads (0: every core).
    """

    name = "numpy"

    def __init__(self, threads: int = 0) -> None:
        self.threads = threads if threads > 0 else default_threads()

    def rollout(
        self, robot: Robot, params: SimParams, controllers: np.ndarray, steps: int
    ) -> RolloutResult:
        """Run one rollout per (simulator, controller) pair.

        Args:
            robot: the robot.
            params: the batch's simulators (masses and lags), batch B.
            controllers: (B, 68) controller genomes.
            steps: control steps.

        Returns:
            The rollouts' delivered sensors, centre-of-mass paths and instability flags.
        """
        n = len(params)
        weights = unpack(controllers)
        if weights.W_in.shape[0] != n:
            raise ValueError(f"{n} simulators but {weights.W_in.shape[0]} controllers")
        substeps = robot.spec.substeps
        batch = Batch(robot.model, n, nthread=min(self.threads, n))
        ids = robot.body_ids
        mass = batch.expand("body_mass")
        inertia = batch.expand("body_inertia")
        mass[:, ids] = params.masses
        inertia[:, ids] = scaled_inertia(robot, params.masses)
        batch.set_const()
        # Bind every field before the first call: a field bound later reads zero until then.
        qpos = batch.bind("qpos")
        ctrl = batch.bind("ctrl")
        sensordata = batch.bind("sensordata")
        subtree_com = batch.bind("subtree_com")
        # The standing keyframe, then mj_forward with zero commands: step-0 touch.
        batch.reset(keyframe=robot.stand_key)

        hips = robot.hip_qpos
        touch = robot.touch_adr
        root = int(robot.body_ids[0])  # the torso's subtree holds all nine bodies
        lags = params.lags
        rows = np.arange(n)[:, None]
        cols = np.arange(N_SENSORS)[None, :]
        raw = np.zeros((n, steps, N_SENSORS))
        delivered = np.zeros((n, steps, N_SENSORS))
        com = np.empty((n, steps + 1, 3))
        com[:, 0] = subtree_com[:, root]
        h = np.zeros((n, N_HIDDEN))
        motors = np.empty((n, steps, N_SENSORS))
        for t in range(steps):
            raw[:, t, :N_TOUCH] = sensordata[:, touch] > 0.0
            raw[:, t, N_TOUCH:] = np.clip(qpos[:, hips] / ANGLE_SCALE, -1.0, 1.0)
            src = t - lags
            x = raw[rows, np.maximum(src, 0), cols]
            x[src < 0] = 0.0
            delivered[:, t] = x
            h, m = network_step(weights, x, h, out=motors[:, t])
            ctrl[:] = m * ANGLE_SCALE
            # After a call, derived fields describe the state before its last substep:
            # one single substep first makes subtree_com that of s_t.
            batch.step()
            com[:, t] = subtree_com[:, root]
            if substeps > 1:
                batch.step(nstep=substeps - 1)
        batch.forward(stage=mujoco.mjtStage.mjSTAGE_POS)  # kinematics of the final state
        com[:, steps] = subtree_com[:, root]
        unstable = (batch.warning[:, :, 1].sum(axis=1) > 0) | ~np.isfinite(com).all(axis=(1, 2))
        return RolloutResult(sensors=delivered, com=com, motors=motors, unstable=unstable)
