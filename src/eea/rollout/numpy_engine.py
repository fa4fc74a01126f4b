"""The reference engine: `mujoco.batch.Batch` steps the physics, NumPy runs the network.

It implements the sensor convention of `eea.rollout.base` step by step in Python; the
compiled engine (`eea.rollout.c_engine`) must agree with it.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco.batch import Batch

from eea.controller import N_HIDDEN, network_step, unpack
from eea.robot import ANGLE_SCALE, N_SENSORS, N_TOUCH, Robot
from eea.rollout.base import RolloutResult, check_batch, default_threads
from eea.rollout.c_engine import quiet_mujoco_warnings
from eea.simparams import SimParams, scaled_inertia


class NumpyEngine:
    """The reference engine: `mujoco.batch.Batch` steps the physics, NumPy the network.

    Args:
        threads: physics threads (0: every core).
    """

    name = "numpy"

    def __init__(self, threads: int = 0) -> None:
        self.threads = threads if threads > 0 else default_threads()
        quiet_mujoco_warnings()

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
        weights = unpack(check_batch(params, controllers))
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
