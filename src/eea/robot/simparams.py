"""Simulators: a robot with some model fields changed and its sensors lagged (SPEC §3, §7).

A *simulator* is the default robot with values for a table of model fields
(`eea.robot.parameters.Field`: masses, frictions, gains, force limits, dampings) and one lag per
wired sensor. The paper's simulator changes the masses of bodies 1-9 and lags the 8
sensors; its table is the robot's ``mass_fields``, the table a `SimParams` without
``fields`` has.

The estimation searches genomes in [-1, 1], one gene per declared parameter
(`eea.robot.parameters.Parameter`), decoded linearly onto each parameter's range (lags
rounded to whole steps). For the paper's defaults that is 17 genes:

* genes 1-9: mass increase of body b, ``(g + 1) / 2 * max_mass_increase`` kg (in [0, 3]);
* genes 10-17: lag of sensor j, ``round((g + 1) / 2 * max_lag)`` steps (in {0, ..., 20}),

and the candidate simulator has masses ``default + increase`` and those lags. Changing a
body's mass keeps its shape: its inertia is scaled by the same factor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import Field, Parameter
from eea.robot.quadruped import BODY_NAMES, SENSOR_NAMES
from eea.robot.writes import changed_model, default_values

N_BODIES = len(BODY_NAMES)
N_SENSORS = len(SENSOR_NAMES)
N_GENES = N_BODIES + N_SENSORS
"""Genes of the paper's estimation (the built-in quadruped's default unknowns)."""
MASS_NAMES: tuple[str, ...] = tuple(f"mass_increase_{b}" for b in range(1, N_BODIES + 1))
LAG_NAMES: tuple[str, ...] = tuple(f"lag_{j}" for j in range(1, N_SENSORS + 1))
PARAMETER_NAMES: tuple[str, ...] = MASS_NAMES + LAG_NAMES
"""Names of the paper's 17 estimated parameters, in genome order."""


@dataclass(frozen=True)
class SimParams:
    """A batch of simulators: values of a field table and sensor lags.

    Attributes:
        values: (batch, q) the fields' model values (absolute masses in kg, gain factors,
            absolute frictions, force limits and dampings).
        lags: (batch, s) integer lags of the wired sensors (control steps).
        fields: the q fields, or None for the robot's ``mass_fields`` (the paper's
            simulators: ``values`` are then the absolute masses of bodies 1-9).
    """

    values: np.ndarray
    lags: np.ndarray
    fields: tuple[Field, ...] | None = None

    def __post_init__(self) -> None:
        values = np.atleast_2d(np.asarray(self.values, dtype=np.float64))
        lags = np.atleast_2d(np.asarray(self.lags))
        if values.ndim != 2 or lags.ndim != 2:
            raise ValueError(f"values and lags must be 2-D, got {values.shape} and {lags.shape}")
        if self.fields is not None and values.shape[1] != len(self.fields):
            raise ValueError(f"values must be (batch, {len(self.fields)}), got {values.shape}")
        if values.shape[0] != lags.shape[0]:
            raise ValueError("values and lags must have the same batch size")
        if not np.array_equal(lags, np.rint(lags)) or (lags < 0).any():
            raise ValueError("lags must be non-negative whole numbers of steps")
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "lags", lags.astype(np.int64))

    def __len__(self) -> int:
        return int(self.values.shape[0])

    @property
    def masses(self) -> np.ndarray:
        """(batch, q) the values of a mass-only table (the paper's simulators)."""
        if self.fields is not None and any(f.kind != "body_mass" for f in self.fields):
            raise ValueError("this simulator table holds more than body masses")
        return self.values

    def mass_columns(self) -> np.ndarray:
        """(b,) indices of the body-mass fields (every column without a table)."""
        if self.fields is None:
            return np.arange(self.values.shape[1])
        return np.array(
            [i for i, f in enumerate(self.fields) if f.kind == "body_mass"], dtype=np.intp
        )

    def table(self, robot: Robot) -> tuple[Field, ...]:
        """The field table, the robot's ``mass_fields`` where none was given."""
        return robot.mass_fields if self.fields is None else self.fields

    def check(self, robot: Robot) -> None:
        """Raise ValueError where the batch does not fit the robot."""
        q, s = len(self.table(robot)), robot.wiring.n_sensors
        if self.values.shape[1] != q or self.lags.shape[1] != s:
            raise ValueError(
                f"simulators must have {q} field values and {s} lags, got "
                f"{self.values.shape[1]} and {self.lags.shape[1]}"
            )

    @classmethod
    def default(
        cls, robot: Robot, n: int = 1, fields: tuple[Field, ...] | None = None
    ) -> SimParams:
        """``n`` copies of the default simulator (default values, no lags)."""
        table = robot.mass_fields if fields is None else fields
        base = default_values(robot.model, table)
        lags = np.zeros((n, robot.wiring.n_sensors), np.int64)
        return cls(np.tile(base, (n, 1)), lags, fields)

    def take(self, index: np.ndarray | slice | int) -> SimParams:
        """The simulators at ``index`` (rows), same table."""
        return SimParams(
            np.atleast_2d(self.values[index]), np.atleast_2d(self.lags[index]), self.fields
        )

    def repeat(self, n: int) -> SimParams:
        """Each simulator repeated ``n`` times in a row: batch ``len(self) * n``."""
        return SimParams(
            np.repeat(self.values, n, axis=0), np.repeat(self.lags, n, axis=0), self.fields
        )

    def tile(self, n: int) -> SimParams:
        """The whole batch repeated ``n`` times: batch ``len(self) * n``."""
        return SimParams(np.tile(self.values, (n, 1)), np.tile(self.lags, (n, 1)), self.fields)

    def model(self, robot: Robot, row: int = 0) -> mujoco.MjModel:
        """A copy of the robot's model with simulator ``row``'s fields written in."""
        return changed_model(robot.model, self.table(robot), self.values[row])


def concat(batches: list[SimParams]) -> SimParams:
    """Batches with one table, one after the other."""
    fields = batches[0].fields
    if any(b.fields != fields for b in batches):
        raise ValueError("simulator batches to join must share their field table")
    return SimParams(
        np.concatenate([b.values for b in batches]),
        np.concatenate([b.lags for b in batches]),
        fields,
    )


@dataclass(frozen=True)
class EstimationSpace:
    """The coding of simulator modifications: one gene per declared parameter.

    Attributes:
        parameters: the unknowns, in gene order.
        sensors: the robot's wired sensors (lags of sensors without a parameter are 0).
        defaults: (p,) each parameter's value in the unchanged robot (0 for masses and
            lags: a mass parameter is an increase).
        fields: the model fields of the non-lag parameters, in gene order, or None when
            they are exactly the robot's mass table (the paper).
        model_values: (p,) each parameter's value in the robot's model as it is (no mass
            added, no lag, the file's friction, ...), or None: 0 for every parameter.
    """

    parameters: tuple[Parameter, ...]
    sensors: tuple[str, ...]
    field_defaults: np.ndarray
    fields: tuple[Field, ...] | None
    model_values: np.ndarray | None = None

    @property
    def unchanged(self) -> np.ndarray:
        """(p,) the genome of the model as it is.

        Each gene at the model's value, or at the nearest end of its range where the
        model's value lies outside it.
        """
        values = np.zeros(self.n_genes) if self.model_values is None else self.model_values
        return self.encode(np.clip(values, self.low, self.high))[0]

    @property
    def n_genes(self) -> int:
        """Genes of an estimation genome."""
        return len(self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        """The parameters' columns, in gene order (``mass_increase_1``, ... ``lag_8``)."""
        return tuple(p.column for p in self.parameters)

    @property
    def is_lag(self) -> np.ndarray:
        """(p,) True for the lag parameters."""
        return np.array([p.integer for p in self.parameters], dtype=bool)

    @property
    def is_mass(self) -> np.ndarray:
        """(p,) True for the body-mass parameters."""
        return np.array([p.kind == "body_mass" for p in self.parameters], dtype=bool)

    @property
    def low(self) -> np.ndarray:
        """(p,) each parameter's smallest value."""
        return np.array([p.low for p in self.parameters], dtype=np.float64)

    @property
    def high(self) -> np.ndarray:
        """(p,) each parameter's largest value."""
        return np.array([p.high for p in self.parameters], dtype=np.float64)

    def decode(self, genomes: np.ndarray) -> np.ndarray:
        """Genes to parameter values.

        Args:
            genomes: (batch, p) or (p,) values in [-1, 1].

        Returns:
            (batch, p) values in each parameter's range (lags whole numbers).
        """
        g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
        if g.shape[1] != self.n_genes:
            raise ValueError(f"estimation genomes must have {self.n_genes} genes, got {g.shape[1]}")
        unit = (np.clip(g, -1.0, 1.0) + 1.0) / 2.0
        values = self.low + unit * (self.high - self.low)
        lag = self.is_lag
        values[:, lag] = np.rint(values[:, lag])
        return values

    def encode(self, values: np.ndarray) -> np.ndarray:
        """Parameter values to genes; the inverse of `decode` on its range.

        Args:
            values: (batch, p) or (p,) values.

        Returns:
            (batch, p) genes in [-1, 1].
        """
        v = np.atleast_2d(np.asarray(values, dtype=np.float64))
        span = np.where(self.high > self.low, self.high - self.low, 1.0)
        return np.clip((v - self.low) / span * 2 - 1, -1.0, 1.0)

    def split(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Decoded values (batch, p) to (mass increases (batch, b), lags (batch, l) int)."""
        v = np.atleast_2d(values)
        return v[:, self.is_mass], v[:, self.is_lag].astype(np.int64)

    def join(self, increases: np.ndarray, lags: np.ndarray) -> np.ndarray:
        """(mass increases, lags) to values (batch, p), for a space of masses and lags only."""
        inc, lag = np.atleast_2d(increases), np.atleast_2d(lags)
        out = np.empty((max(len(inc), len(lag)), self.n_genes))
        if (self.is_mass | self.is_lag).all():
            out[:, self.is_mass], out[:, self.is_lag] = inc, lag
            return out
        raise ValueError("join needs a space of body masses and lags only")

    def simulators(self, genomes: np.ndarray) -> SimParams:
        """The candidate simulators that genomes (batch, p) encode (masses: default + increase)."""
        return self.simulators_of(self.decode(genomes))

    def simulators_of(self, values: np.ndarray) -> SimParams:
        """The simulators of decoded parameter values (batch, p)."""
        values = np.atleast_2d(values)
        lag = self.is_lag
        fields = values[:, ~lag] + self.field_defaults
        lags = np.zeros((len(values), len(self.sensors)), np.int64)
        for k, p in enumerate(self.parameters):
            if p.integer:
                lags[:, self.sensors.index(p.name)] = values[:, k]
        return SimParams(fields, lags, self.fields)


def scaled_inertia(robot: Robot, masses: np.ndarray) -> np.ndarray:
    """Principal inertias of the robot's mass bodies for new masses (inertia scaled by mass).

    Args:
        robot: the robot (its default model gives the default inertias).
        masses: (batch, b) absolute masses (kg) of ``robot.mass_bodies``.

    Returns:
        (batch, b, 3) principal inertias (kg m^2).
    """
    ids = robot.body_ids
    factor = np.asarray(masses, dtype=np.float64) / robot.model.body_mass[ids]
    return robot.model.body_inertia[ids][None, :, :] * factor[:, :, None]


def apply_to_model(robot: Robot, masses: np.ndarray) -> mujoco.MjModel:
    """A copy of the robot's model with new masses of its mass bodies (for single runs).

    Args:
        robot: the robot.
        masses: (b,) absolute masses (kg).

    Returns:
        A new MjModel with ``body_mass``, ``body_inertia`` and the derived constants
        (``mj_setConst``) updated.
    """
    return changed_model(robot.model, robot.mass_fields, np.asarray(masses, dtype=np.float64))


def default_parameters(
    robot: Robot, max_mass_increase: float, max_lag: int
) -> tuple[Parameter, ...]:
    """The unknowns when none are declared: every mass body's mass and every sensor's lag.

    For the built-in quadruped these are Table 1's bodies 1-9 and sensors 1-8, labelled by
    number (``mass_increase_1``, ``lag_8``); for an MJCF robot its bodies with mass and its
    wired sensors, labelled by name.
    """
    numbered = robot.builtin
    masses = tuple(
        Parameter("body_mass", b, 0.0, max_mass_increase, str(i + 1) if numbered else b)
        for i, b in enumerate(robot.mass_bodies)
    )
    lags = tuple(
        Parameter("sensor_lag", s, 0.0, float(max_lag), str(j + 1) if numbered else s)
        for j, s in enumerate(robot.wiring.sensor_names)
    )
    return masses + lags


def paper_space(robot: Robot, max_mass_increase: float = 3.0, max_lag: int = 20) -> EstimationSpace:
    """The default unknowns of a robot (the paper's 17 for the quadruped)."""
    return make_space(robot, default_parameters(robot, max_mass_increase, max_lag))


def make_space(robot: Robot, parameters: tuple[Parameter, ...]) -> EstimationSpace:
    """The estimation's coding of these parameters on this robot.

    Raises:
        ConfigError: for a parameter naming nothing in the robot (one line), or a sensor
            lagged twice.
    """
    where = "config [[estimation.parameters]]"
    sensors = robot.wiring.sensor_names
    lagged = [p.name for p in parameters if p.integer]
    for name in lagged:
        if name not in sensors:
            raise ConfigError(f"{where}: sensor {name!r} is not one the robot's network reads")
    if len(set(lagged)) != len(lagged):
        raise ConfigError(f"{where}: a sensor has two lag parameters")
    fields = tuple(p.field for p in parameters if not p.integer)
    try:
        defaults = default_values(robot.model, fields)  # resolves every name
    except ValueError as err:
        raise ConfigError(f"{where}: {err}") from None
    kinds = [f.kind for f in fields]
    field_defaults = np.where(np.array(kinds) == "body_mass", defaults, 0.0) if fields else defaults
    model_values = np.zeros(len(parameters))  # masses are increases, lags 0 in the model
    model_values[[not p.integer for p in parameters]] = np.where(
        np.array(kinds) == "body_mass", 0.0, defaults
    )
    return EstimationSpace(
        parameters, sensors, np.asarray(field_defaults, dtype=np.float64), fields, model_values
    )


def estimation_space(config: Any, robot: Robot) -> EstimationSpace:
    """The estimation's space of a configuration on a robot.

    The declared ``[[estimation.parameters]]``, or the default unknowns with
    ``max_mass_increase`` and ``max_lag``. A run builds it once (`eea.cycle.problem`).

    Raises:
        ConfigError: for a declared parameter that names nothing in the robot.
    """
    est = config.estimation
    declared = tuple(est.parameters)
    default = default_parameters(robot, float(est.max_mass_increase), int(est.max_lag))
    return make_space(robot, declared or default)
