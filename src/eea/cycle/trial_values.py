"""Unknowns that change from trial to trial (docs/spec.md §14): fitted per trial, on a grid.

A real robot's floor is not the same in every trial: its friction, say, changes a few per
cent between trials. A simulator that shares one friction across the trials can then fit
them only by trading that variation against the masses, and the estimate is biased by it
however many trials there are. ``[[estimation.trial_parameters]]`` declares such a
quantity: every trial gets its own value, and the estimation fits it for each trial.

Each trial parameter's range is cut into ``[estimation] trial_levels`` grid values. For a
genome, a trial's value is the grid value at which that trial's own fitness (the rolling
mean metric over that controller alone) is best: the *profile* of the fitness over the
trial values. Since a trial's value changes only that trial's rollout, the trials are
fitted independently, at ``levels`` rollouts per trial and parameter, one parameter after
the other in declaration order (`eea.cycle.scoring.fit_trial_values`). The estimation's
fitness of a genome is the mean over the trials of those best per-trial fits, so the truth
with the trials' own values (when they lie on the grid) scores exactly 1. The search
scores every candidate so (`eea.cycle.estimation.estimate`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eea.errors import ConfigError
from eea.robot.model import Robot
from eea.robot.parameters import Field, Parameter
from eea.robot.simparams import SimParams
from eea.robot.writes import default_values


@dataclass(frozen=True)
class TrialSpace:
    """The trial parameters of a configuration, resolved on its robot.

    Attributes:
        parameters: the t declared trial parameters.
        fields: (t,) the model field each writes.
        grid: (t, levels) each parameter's grid values (its units: kg added for a mass).
        offset: (t,) what turns a value into the field's model value (a mass's default).
        nominal: (t,) each parameter's value before any trial is fitted: the unchanged
            model's where it lies in the range, else the range's middle.
    """

    parameters: tuple[Parameter, ...]
    fields: tuple[Field, ...]
    grid: np.ndarray
    offset: np.ndarray
    nominal: np.ndarray

    @property
    def levels(self) -> int:
        """Grid values per parameter."""
        return int(self.grid.shape[1])

    def initial(self, trials: int) -> np.ndarray:
        """(trials, t) every trial at the nominal values."""
        return np.tile(self.nominal, (trials, 1))


def trial_space(
    parameters: tuple[Parameter, ...], levels: int, robot: Robot, estimated: tuple[Field, ...]
) -> TrialSpace | None:
    """Resolve ``[[estimation.trial_parameters]]`` on a robot (None where none is declared).

    Args:
        parameters: the declared trial parameters.
        levels: ``[estimation] trial_levels``.
        robot: the robot.
        estimated: the fields the estimation's shared unknowns write.

    Raises:
        ConfigError: for a lag, a name the robot does not have, or a field that is also a
            shared unknown (one line each).
    """
    if not parameters:
        return None
    fields, offset, nominal = [], [], []
    for i, p in enumerate(parameters):
        at = f"config [[estimation.trial_parameters]] {i + 1}"
        if p.integer:
            raise ConfigError(f"{at} kind must be a continuous kind, not sensor_lag")
        if p.field in estimated:
            raise ConfigError(
                f"{at} {p.kind} of {p.name!r} is also an [[estimation.parameters]] unknown"
            )
        try:
            default = float(default_values(robot.model, (p.field,))[0])
        except ValueError as err:
            raise ConfigError(f"{at}: {err}") from None
        base = default if p.kind == "body_mass" else 0.0
        value = default - base
        fields.append(p.field)
        offset.append(base)
        nominal.append(value if p.low <= value <= p.high else (p.low + p.high) / 2)
    grid = np.stack([np.linspace(p.low, p.high, levels) for p in parameters])
    return TrialSpace(
        tuple(parameters), tuple(fields), grid, np.array(offset), np.array(nominal, dtype=float)
    )


def with_trial_values(params: SimParams, space: TrialSpace, values: np.ndarray) -> SimParams:
    """Simulators (n of them) with each row's trial values appended as fields.

    Args:
        params: (n) simulators of the shared unknowns.
        space: the trial parameters.
        values: (n, t) each simulator's trial values.
    """
    if params.fields is None:
        raise ValueError("trial parameters need a simulator with a field table")
    table = np.hstack([params.values, np.asarray(values, dtype=np.float64) + space.offset])
    return SimParams(table, params.lags, params.fields + space.fields)
