"""Noisy simulated targets: trial-to-trial variation, as a real robot has (docs/spec.md §14).

A target file may add a table ``[target.noise]``::

    [target.noise]
    seed = 0                # the noise's own seed (not the run's)
    sensor_sd = 0.02        # N(0, sd) on every delivered input that is not touch, clipped
                            # to [-1, 1]; or one sd per sensor kind: {jointpos = 0.02}
    touch_flip = 0.01       # probability that a delivered touch sample reads the opposite
    start_qpos_sd = 0.002   # N(0, sd) on every degree of freedom of the root's subtree at
                            # the start (m, rad; integrated, so a free joint stays a pose)
    actuator_sd = 0.0       # N(0, sd x the ctrlrange's width) on every motor command
    [[target.noise.parameters]]   # a parameter redrawn every trial: N(target's value, sd)
    kind = "geom_friction"
    geom = "*"
    sd = 0.05

Every term acts inside the closed loop: the network reads the noisy sensors, the robot
moves with the noisy commands, and the recording holds what the network read. Trial k's
noise is drawn from ``SeedSequence(seed, spawn_key=(k,))``, one child stream per term, so
the same trial gives the same noise in a resumed run and through ``eea target`` (which
receives k in the request), and a term left at 0 changes nothing in the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import MAX_MASS, Field, parse_head
from eea.robot.simparams import SimParams
from eea.robot.wiring import IN_TOUCH, SENSOR_KINDS
from eea.robot.writes import default_values
from eea.rollout import Perturbation

NOISE_KEYS = ("seed", "sensor_sd", "touch_flip", "start_qpos_sd", "actuator_sd", "parameters")
"""The keys of ``[target.noise]``."""

_BOUNDS: dict[str, tuple[float, float]] = {
    "sensor_sd": (0.0, 2.0),
    "touch_flip": (0.0, 1.0),
    "start_qpos_sd": (0.0, 1.0),
    "actuator_sd": (0.0, 1.0),
}
"""Where each term's value must lie (input units, probability, m or rad, share of range)."""

SCALED_KINDS = tuple(k for k in SENSOR_KINDS.values() if k != "touch")
"""Sensor kinds ``sensor_sd`` may name (touch has ``touch_flip``)."""


@dataclass(frozen=True)
class NoiseSpec:
    """A simulated target's trial-to-trial variation (all zero: none).

    Attributes:
        seed: the noise's seed.
        sensor_sd: SD added to every non-touch input.
        sensor_sd_by_kind: ``(kind, sd)`` pairs that replace ``sensor_sd`` for that kind.
        touch_flip: probability a touch sample is flipped.
        start_qpos_sd: SD of the start pose (m, rad) of every dof of the root's subtree.
        actuator_sd: SD of every motor command, as a share of its ctrlrange's width.
        parameters: ``(kind, name, sd)``: parameters redrawn every trial.
    """

    seed: int = 0
    sensor_sd: float = 0.0
    sensor_sd_by_kind: tuple[tuple[str, float], ...] = ()
    touch_flip: float = 0.0
    start_qpos_sd: float = 0.0
    actuator_sd: float = 0.0
    parameters: tuple[tuple[str, str, float], ...] = ()

    @property
    def active(self) -> bool:
        """Whether any term is non-zero (a target without is exactly the noise-free one)."""
        sds = [self.sensor_sd, self.touch_flip, self.start_qpos_sd, self.actuator_sd]
        sds += [sd for _, sd in self.sensor_sd_by_kind] + [sd for *_, sd in self.parameters]
        return any(v > 0 for v in sds)

    def to_toml(self, entity: dict[str, str]) -> str:
        """The ``[target.noise]`` tables of a target file (``entity``: kind -> key)."""
        sensor = (
            "{" + ", ".join(f"{k} = {v!r}" for k, v in self.sensor_sd_by_kind) + "}"
            if self.sensor_sd_by_kind
            else repr(self.sensor_sd)
        )
        text = (
            f"[target.noise]\nseed = {self.seed}\nsensor_sd = {sensor}\n"
            f"touch_flip = {self.touch_flip!r}\nstart_qpos_sd = {self.start_qpos_sd!r}\n"
            f"actuator_sd = {self.actuator_sd!r}\n\n"
        )
        for kind, name, sd in self.parameters:
            text += (
                f'[[target.noise.parameters]]\nkind = "{kind}"\n'
                f'{entity[kind]} = "{name}"\nsd = {sd!r}\n\n'
            )
        return text


def _sd(at: str, value: object, low: float, high: float) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or not low <= value <= high:  # type: ignore[arg-type,operator]
        raise ConfigError(f"{at} must be a finite number in [{low:g}, {high:g}], got {value!r}")
    return float(value)  # type: ignore[arg-type]


def parse_noise(where: str, raw: object, max_lag: int = 20) -> NoiseSpec:
    """Validate ``[target.noise]``.

    Args:
        where: the target, for messages (``target 'noisy.toml'``).
        raw: the parsed table.
        max_lag: the largest lag, the bound of a lag's SD.

    Raises:
        ConfigError: one line naming the field and what is allowed.
    """
    at = f"{where} [target.noise]"
    if not isinstance(raw, dict):
        raise ConfigError(f"{at} must be a table")
    for key in raw:
        if key not in NOISE_KEYS:
            raise ConfigError(f"{at} has an unknown key {key!r}; allowed: {', '.join(NOISE_KEYS)}")
    seed = raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise ConfigError(f"{at} seed must be a whole number >= 0, got {seed!r}")
    values = {
        k: _sd(f"{at} {k}", raw[k], *b) for k, b in _BOUNDS.items() if k in raw and k != "sensor_sd"
    }
    sensor, by_kind = 0.0, ()
    if isinstance(raw.get("sensor_sd"), dict):
        for kind, sd in raw["sensor_sd"].items():
            if kind not in SCALED_KINDS:
                raise ConfigError(
                    f"{at} sensor_sd has an unknown sensor kind {kind!r}; allowed: "
                    f"{', '.join(SCALED_KINDS)} (touch noise is touch_flip)"
                )
            by_kind += ((kind, _sd(f"{at} sensor_sd.{kind}", sd, *_BOUNDS["sensor_sd"])),)
    elif "sensor_sd" in raw:
        sensor = _sd(f"{at} sensor_sd", raw["sensor_sd"], *_BOUNDS["sensor_sd"])
    parameters = ()
    if "parameters" in raw:
        tables = raw["parameters"]
        if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
            raise ConfigError(f"{at} parameters must be a list of tables")
        for i, table in enumerate(tables):
            pat = f"{where} [[target.noise.parameters]] {i + 1}"
            kind, name = parse_head(pat, table, "sd")
            if "sd" not in table:
                raise ConfigError(f"{pat} is missing sd")
            high = {"sensor_lag": float(max_lag), "body_mass": MAX_MASS}.get(kind, 1e7)
            parameters += ((kind, name, _sd(f"{pat} sd", table["sd"], 0.0, high)),)
    return NoiseSpec(seed, sensor, by_kind, parameters=parameters, **values)


def input_kinds(robot: Robot) -> tuple[str, ...]:
    """The sensor kind of each network input (``touch``, ``jointpos``, ...), (inputs,)."""
    model, wiring = robot.model, robot.wiring
    out = []
    for s in wiring.in_sensor:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, wiring.sensor_names[s])
        out.append(SENSOR_KINDS[int(model.sensor_type[sid])])
    return tuple(out)


def subtree_dofs(robot: Robot) -> np.ndarray:
    """(nv,) True for every degree of freedom of a body in the root's subtree."""
    model, root = robot.model, robot.wiring.root
    inside = np.zeros(model.nbody, dtype=bool)
    for b in range(model.nbody):
        c = b
        while c > 0 and c != root:
            c = int(model.body_parentid[c])
        inside[b] = c == root
    return inside[model.dof_bodyid]


def draw_noise(
    noise: NoiseSpec, robot: Robot, params: SimParams, trial: int, steps: int
) -> tuple[SimParams, np.ndarray | None, Perturbation]:
    """Trial ``trial``'s noise: the target's simulator for it and the rollout's additions.

    Args:
        noise: the noise model.
        robot: the robot.
        params: the noise-free target (batch 1).
        trial: the trial's index (from 1).
        steps: the trial's control steps.

    Returns:
        The simulator (batch 1) with the redrawn parameters; the start pose, (nq,)
        positions (the start keyframe's with the jitter integrated by
        `mujoco.mj_integratePos`, so a free joint stays a pose), or None without jitter;
        and the `Perturbation`.

    Raises:
        ConfigError: for a redrawn parameter that does not fit the robot.
    """
    streams = np.random.SeedSequence(noise.seed, spawn_key=(trial,)).spawn(5)
    rng = [np.random.Generator(np.random.PCG64(s)) for s in streams]
    params = _redrawn(noise, robot, params, rng[0])
    model, wiring = robot.model, robot.wiring
    start = None
    if noise.start_qpos_sd > 0:
        dofs = subtree_dofs(robot)
        dq = np.zeros(model.nv)
        dq[dofs] = rng[1].normal(0.0, noise.start_qpos_sd, int(dofs.sum()))
        start = robot.start_qpos
        mujoco.mj_integratePos(model, start, dq, 1.0)
    touch = wiring.in_kind == IN_TOUCH
    n_in = len(touch)
    by_kind = dict(noise.sensor_sd_by_kind)
    sd = np.array(
        [0.0 if k == "touch" else by_kind.get(k, noise.sensor_sd) for k in input_kinds(robot)]
    )
    sensor = rng[2].normal(size=(steps, n_in)) * sd if (sd > 0).any() else None
    flip = None
    if noise.touch_flip > 0 and touch.any():
        flip = (rng[3].random((steps, n_in)) < noise.touch_flip) & touch
    motor = None
    if noise.actuator_sd > 0:
        # A share of the ctrlrange's width (2 x half) is twice that share of the neuron's [-1, 1].
        motor = rng[4].normal(0.0, 2.0 * noise.actuator_sd, (steps, len(wiring.act_id)))
    return params, start, Perturbation(sensor, flip, motor)


def _redrawn(
    noise: NoiseSpec, robot: Robot, params: SimParams, rng: np.random.Generator
) -> SimParams:
    """The target's simulator with each noisy parameter drawn around its value."""
    if not noise.parameters:
        return params
    fields = list(params.fields or ())
    values = list(params.values[0])
    lags = params.lags.copy()
    names = robot.wiring.sensor_names
    for i, (kind, name, sd) in enumerate(noise.parameters):
        at = f"[[target.noise.parameters]] {i + 1}"
        draw = float(rng.normal(0.0, sd))
        if kind == "sensor_lag":
            if name not in names:
                raise ConfigError(f"{at}: sensor {name!r} is not read by the network")
            j = names.index(name)
            lags[0, j] = max(0, int(round(lags[0, j] + draw)))
            continue
        field = Field(kind, name)
        if field not in fields:
            try:
                default = float(default_values(robot.model, (field,))[0])
            except ValueError as err:
                raise ConfigError(f"{at}: {err}") from None
            fields.append(field)
            values.append(default)
        k = fields.index(field)
        floor = 1e-6 if kind == "body_mass" else 0.0
        values[k] = max(floor, values[k] + draw)
    return SimParams(np.array([values]), lags, tuple(fields))
