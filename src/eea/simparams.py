"""The simulator's unknowns: 9 body masses and 8 sensor lags (SPEC §3, §7).

A *simulator* is the default robot with a set of absolute body masses and sensor lags.
The estimation phase searches over 17-gene genomes in [-1, 1] that decode to

* genes 1-9: mass increase of body b, ``(g + 1) / 2 * max_mass_increase`` kg (in [0, 3]);
* genes 10-17: lag of sensor j, ``round((g + 1) / 2 * max_lag)`` steps (in {0, ..., 20}),

and the candidate simulator has masses ``default + increase`` and those lags. Changing a
body's mass keeps its shape: its inertia is scaled by the same factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from eea.robot import N_BODIES, N_SENSORS, Robot

N_GENES = N_BODIES + N_SENSORS
MASS_NAMES: tuple[str, ...] = tuple(f"mass_increase_{b}" for b in range(1, N_BODIES + 1))
LAG_NAMES: tuple[str, ...] = tuple(f"lag_{j}" for j in range(1, N_SENSORS + 1))
PARAMETER_NAMES: tuple[str, ...] = MASS_NAMES + LAG_NAMES
"""Names of the 17 estimated parameters, in genome order."""


@dataclass(frozen=True)
class SimParams:
    """A batch of simulators: absolute masses and sensor lags.

    Attributes:
        masses: (batch, 9) absolute masses of bodies 1-9 (kg).
        lags: (batch, 8) integer lags of sensors T1-T4, A1-A4 (control steps).
    """

    masses: np.ndarray
    lags: np.ndarray

    def __post_init__(self) -> None:
        masses = np.atleast_2d(np.asarray(self.masses, dtype=np.float64))
        lags = np.atleast_2d(np.asarray(self.lags))
        if masses.shape[1:] != (N_BODIES,) or lags.shape[1:] != (N_SENSORS,):
            raise ValueError(
                f"masses must be (batch, 9) and lags (batch, 8), got "
                f"{masses.shape} and {lags.shape}"
            )
        if masses.shape[0] != lags.shape[0]:
            raise ValueError("masses and lags must have the same batch size")
        if not np.array_equal(lags, np.rint(lags)) or (lags < 0).any():
            raise ValueError("lags must be non-negative whole numbers of steps")
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "lags", lags.astype(np.int64))

    def __len__(self) -> int:
        return int(self.masses.shape[0])

    @classmethod
    def default(cls, robot: Robot, n: int = 1) -> SimParams:
        """``n`` copies of the default simulator (default masses, no lags)."""
        return cls(np.tile(robot.default_masses, (n, 1)), np.zeros((n, N_SENSORS), np.int64))

    def repeat(self, n: int) -> SimParams:
        """Each simulator repeated ``n`` times in a row: batch ``len(self) * n``."""
        return SimParams(np.repeat(self.masses, n, axis=0), np.repeat(self.lags, n, axis=0))

    def tile(self, n: int) -> SimParams:
        """The whole batch repeated ``n`` times: batch ``len(self) * n``."""
        return SimParams(np.tile(self.masses, (n, 1)), np.tile(self.lags, (n, 1)))


@dataclass(frozen=True)
class EstimationSpace:
    """The 17-gene coding of simulator modifications (the ``[estimation]`` ranges).

    Attributes:
        max_mass_increase: the largest mass increase a gene can encode (kg).
        max_lag: the largest lag a gene can encode (control steps).
    """

    max_mass_increase: float = 3.0
    max_lag: int = 20

    def decode(self, genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Genes to (mass increases, lags).

        Args:
            genomes: (batch, 17) or (17,) values in [-1, 1].

        Returns:
            ``(increases, lags)``: (batch, 9) kg in [0, max_mass_increase] and
            (batch, 8) integers in {0, ..., max_lag}.
        """
        g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
        if g.shape[1] != N_GENES:
            raise ValueError(f"estimation genomes must have {N_GENES} genes, got {g.shape[1]}")
        unit = (np.clip(g, -1.0, 1.0) + 1.0) / 2.0
        increases = unit[:, :N_BODIES] * self.max_mass_increase
        lags = np.rint(unit[:, N_BODIES:] * self.max_lag).astype(np.int64)
        return increases, lags

    def encode(self, increases: np.ndarray, lags: np.ndarray) -> np.ndarray:
        """(mass increases, lags) to genes; the inverse of `decode` on its range.

        Args:
            increases: (batch, 9) or (9,) kg.
            lags: (batch, 8) or (8,) steps.

        Returns:
            (batch, 17) genes in [-1, 1].
        """
        inc = np.atleast_2d(np.asarray(increases, dtype=np.float64))
        lag = np.atleast_2d(np.asarray(lags, dtype=np.float64))
        g = np.concatenate([inc / self.max_mass_increase, lag / self.max_lag], axis=1) * 2 - 1
        return np.clip(g, -1.0, 1.0)

    def simulators(self, robot: Robot, genomes: np.ndarray) -> SimParams:
        """The candidate simulators that genomes encode (default masses + increases)."""
        increases, lags = self.decode(genomes)
        return SimParams(robot.default_masses + increases, lags)


def scaled_inertia(robot: Robot, masses: np.ndarray) -> np.ndarray:
    """Principal inertias of bodies 1-9 for new masses, shapes kept (inertia scaled by mass).

    Args:
        robot: the robot (its default model gives the default inertias).
        masses: (batch, 9) absolute masses (kg).

    Returns:
        (batch, 9, 3) principal inertias (kg m^2).
    """
    factor = np.asarray(masses, dtype=np.float64) / robot.default_masses
    return robot.model.body_inertia[robot.body_ids][None, :, :] * factor[:, :, None]


def apply_to_model(robot: Robot, masses: np.ndarray) -> mujoco.MjModel:
    """A copy of the robot's model with new body masses (for viewing or single runs).

    Args:
        robot: the robot.
        masses: (9,) absolute masses (kg).

    Returns:
        A new MjModel with ``body_mass``, ``body_inertia`` and the derived constants
        (``mj_setConst``) updated.
    """
    model = robot.model.__copy__()
    masses = np.asarray(masses, dtype=np.float64).reshape(N_BODIES)
    model.body_mass[robot.body_ids] = masses
    model.body_inertia[robot.body_ids] = scaled_inertia(robot, masses[None])[0]
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)
    return model
