"""The reference engine: `mujoco.batch.Batch` steps the physics, NumPy runs the network.

It implements the sensor convention of `eea.rollout.base` step by step in Python; the
compiled engine (`eea.rollout.c_engine`) must agree with it.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco.batch import Batch

from eea.robot import stretch
from eea.robot.controller import network_step, unpack
from eea.robot.model import Robot
from eea.robot.simparams import SimParams
from eea.robot.wiring import IN_JOINTPOS, IN_SCALED, IN_TOUCH
from eea.robot.writes import (
    DOF_FIELDS,
    LENGTH_CODES,
    W_BODY_MASS,
    W_FORCE_LIMIT,
    W_GEAR,
    W_GEOM_FRICTION,
    W_GEOM_SOLREF,
    W_SERVO_GAIN,
    W_SERVO_KV,
    Writes,
)
from eea.rollout.base import (
    Perturbation,
    RolloutResult,
    check_batch,
    check_inputs,
    check_start,
    default_threads,
)
from eea.rollout.c_engine import quiet_mujoco_warnings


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
        self,
        robot: Robot,
        params: SimParams,
        controllers: np.ndarray,
        steps: int,
        start: np.ndarray | None = None,
        perturb: Perturbation | None = None,
        inputs: np.ndarray | None = None,
    ) -> RolloutResult:
        """Run one rollout per (simulator, controller) pair.

        Args:
            robot: the robot.
            params: the batch's simulators (field values and lags), batch B.
            controllers: (B, robot.shape.weights) controller genomes.
            steps: control steps.
            start: (B, nq) the positions each rollout starts from instead of the start
                keyframe's (its velocities kept; a recorded start pose), or None.
            perturb: a noisy target's additions, the same for every rollout of the batch
                (None: none; the rollout is then exactly the noise-free one).
            inputs: (B, >= steps, inputs) what each network reads instead of what its
                simulator senses (a replay of recorded inputs: the estimation's ``drive =
                "replay"``); the result still holds what the simulator sensed. None: the
                closed loop.

        Returns:
            The rollouts' delivered sensors, centre-of-mass paths and instability flags.
        """
        n = len(params)
        shape, wiring = robot.shape, robot.wiring
        weights = unpack(check_batch(robot, params, controllers), shape)
        q0 = check_start(robot, n, start)
        inputs = check_inputs(robot, n, steps, inputs)
        substeps = robot.spec.substeps
        batch = Batch(robot.model, n, nthread=min(self.threads, n))
        write_fields(batch, robot, robot.writes(params.table(robot)), params.values)
        batch.set_const()
        # Bind every field before the first call: a field bound later reads zero until then.
        qpos = batch.bind("qpos")
        ctrl = batch.bind("ctrl")
        sensordata = batch.bind("sensordata")
        subtree_com = batch.bind("subtree_com")
        xpos = batch.bind("xpos")
        xmat = batch.bind("xmat")
        # The start keyframe, then mj_forward with zero commands: step-0 sensors.
        batch.reset(keyframe=robot.stand_key)
        if q0 is not None:
            qpos[:] = q0
            batch.forward()

        kind, adr = wiring.in_kind, wiring.in_adr
        touch, pos, scaled = kind == IN_TOUCH, kind == IN_JOINTPOS, kind == IN_SCALED
        offset, scale = wiring.in_offset, wiring.in_scale
        act, centre, half = wiring.act_id, wiring.act_centre, wiring.act_half
        root = wiring.root
        lags = params.lags[:, wiring.in_sensor]  # (n, inputs): each input its sensor's lag
        held = robot.held
        free = None if held is None else np.isnan(held)
        n_in = shape.inputs
        rows = np.arange(n)[:, None]
        cols = np.arange(n_in)[None, :]
        raw = np.zeros((n, steps, n_in))
        delivered = np.zeros((n, steps, n_in))
        com = np.empty((n, steps + 1, 3))
        com[:, 0] = subtree_com[:, root]
        h = np.zeros((n, shape.hidden))
        motors = np.empty((n, steps, shape.outputs))
        health = robot.health
        height = np.empty((n, steps + 1))  # the root's, and its up axis's z: states s_t
        upright = np.empty((n, steps + 1))
        warned = np.zeros((n, steps + 1), dtype=np.int64)  # warnings up to each state's check
        for t in range(steps):
            raw[:, t, touch] = sensordata[:, adr[touch]] > 0.0
            raw[:, t, pos] = np.clip((qpos[:, adr[pos]] - offset[pos]) / scale[pos], -1.0, 1.0)
            raw[:, t, scaled] = np.clip(sensordata[:, adr[scaled]] * scale[scaled], -1.0, 1.0)
            src = t - lags
            x = raw[rows, np.maximum(src, 0), cols]
            x[src < 0] = 0.0
            if perturb is not None:
                x = _perturbed(x, t, touch, perturb)
            if held is not None:  # a stuck sensor (`Robot.stuck`)
                x = np.where(free, x, held)
            delivered[:, t] = x
            if inputs is not None:
                x = inputs[:, t]
            h, m = network_step(weights, x, h, out=motors[:, t])
            if perturb is not None and perturb.motor_add is not None:
                m = np.clip(m + perturb.motor_add[t], -1.0, 1.0)
            u = m * half
            ctrl[:, act] = np.where(centre == 0.0, u, u + centre)
            # After a call, derived fields describe the state before its last substep:
            # one single substep first makes subtree_com that of s_t.
            batch.step()
            com[:, t] = subtree_com[:, root]
            height[:, t], upright[:, t] = xpos[:, root, 2], xmat[:, root, 8]
            warned[:, t] = batch.warning[:, :, 1].sum(axis=1)
            if substeps > 1:
                batch.step(nstep=substeps - 1)
        batch.forward(stage=mujoco.mjtStage.mjSTAGE_POS)  # kinematics of the final state
        com[:, steps] = subtree_com[:, root]
        height[:, steps], upright[:, steps] = xpos[:, root, 2], xmat[:, root, 8]
        warned[:, steps] = batch.warning[:, :, 1].sum(axis=1)
        fell = end_at_falls(health.fallen(height, upright), delivered, com, motors, warned)
        unstable = (warned[:, -1] > 0) | ~np.isfinite(com).all(axis=(1, 2))
        return RolloutResult(
            sensors=delivered, com=com, motors=motors, unstable=unstable, fell=fell
        )


def end_at_falls(
    fallen: np.ndarray,
    sensors: np.ndarray,
    com: np.ndarray,
    motors: np.ndarray,
    warned: np.ndarray,
) -> np.ndarray:
    """End each rollout at its first fall, in place, as the compiled engine stops there.

    Args:
        fallen: (n, steps + 1) where each state was a fall.
        sensors: (n, steps, inputs) delivered inputs: 0 after the fall.
        com: (n, steps + 1, 3) centre of mass: held at the fall's state after it.
        motors: (n, steps, outputs) motor outputs: 0 after the fall.
        warned: (n, steps + 1) MuJoCo's warnings up to each state's check: those after a
            fall are dropped (the last column is then what the rollout counts).

    Returns:
        (n,) int32 the fall's state index, -1 where there was none.
    """
    any_fall = fallen.any(axis=1)
    fell = np.where(any_fall, fallen.argmax(axis=1), -1).astype(np.int32)
    for i in np.flatnonzero(any_fall):
        t = int(fell[i])
        com[i, t + 1 :] = com[i, t]
        sensors[i, t + 1 :] = 0.0
        motors[i, t + 1 :] = 0.0
        warned[i, -1] = warned[i, t]
    return fell


def _perturbed(x: np.ndarray, t: int, touch: np.ndarray, perturb: Perturbation) -> np.ndarray:
    """Step t's delivered inputs (B, inputs) as a noisy target's sensors deliver them."""
    if perturb.touch_flip is not None:
        x = np.where(touch & perturb.touch_flip[t], 1.0 - x, x)
    if perturb.sensor_add is not None:
        x = np.where(touch, x, np.clip(x + perturb.sensor_add[t], -1.0, 1.0))
    return x


def write_fields(batch: Batch, robot: Robot, writes: Writes, values: np.ndarray) -> None:
    """Write each simulation's field values into a batch's per-simulation model fields.

    The same rule as `eea.robot.writes.write_model` and the compiled engine's.

    Args:
        batch: the batch (one simulation per row of ``values``).
        robot: the robot (its model holds the defaults).
        writes: the resolved field table.
        values: (n, q) field values.
    """
    base = robot.model
    lengths = np.isin(writes.code, LENGTH_CODES)
    for code in np.unique(writes.code[~lengths]):
        sel = writes.code == code
        cols, idx = writes.column[sel], writes.index[sel]
        v = values[:, cols]  # (n, w)
        if code == W_BODY_MASS:
            batch.expand("body_mass")[:, idx] = v
            inertia = batch.expand("body_inertia")
            inertia[:, idx] = base.body_inertia[idx][None] * (v / base.body_mass[idx])[:, :, None]
        elif code == W_GEOM_FRICTION:
            batch.expand("geom_friction")[:, idx, 0] = v
        elif code == W_SERVO_GAIN:
            batch.expand("actuator_gainprm")[:, idx, 0] = base.actuator_gainprm[idx, 0] * v
            batch.expand("actuator_biasprm")[:, idx, 1] = base.actuator_biasprm[idx, 1] * v
        elif code == W_GEAR:
            batch.expand("actuator_gear")[:, idx, 0] = base.actuator_gear[idx, 0] * v
        elif code == W_FORCE_LIMIT:
            batch.expand("actuator_forcelimited")[:, idx] = 1
            forcerange = batch.expand("actuator_forcerange")
            forcerange[:, idx, 0] = -v
            forcerange[:, idx, 1] = v
        elif code == W_SERVO_KV:
            batch.expand("actuator_biasprm")[:, idx, 2] = -v
        elif code == W_GEOM_SOLREF:
            batch.expand("geom_solref")[:, idx, 0] = v
        else:
            batch.expand(DOF_FIELDS[int(code)])[:, idx] = v
    for c, code, i, aux in zip(
        *(a[lengths] for a in (writes.column, writes.code, writes.index, writes.aux))
    ):
        stretch.apply(batch.expand, base, int(code), int(i), int(aux), values[:, c])
