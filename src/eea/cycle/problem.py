"""The problem a run works on, resolved once: settings, robot, unknowns, ensemble.

A run's configuration is read and checked once, and everything the phases derive from it
(the robot, the estimation's genome coding, the exploration ensemble's description) is
built here once and handed down, so that no phase re-resolves the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

from eea.config import Config
from eea.cycle.ensemble import EnsembleSpec, ensemble_spec
from eea.cycle.trial_values import TrialSpace, trial_space
from eea.robot.build import robot_for
from eea.robot.contacts import friction_notes
from eea.robot.model import Robot
from eea.robot.simparams import EstimationSpace, estimation_space


@dataclass(frozen=True)
class Problem:
    """A configuration resolved on its robot.

    Attributes:
        config: the validated configuration.
        robot: the robot it describes (`eea.robot.robot_for`).
        space: the estimation's unknowns and their genome coding (the paper's 17 genes
            for the quadruped by default).
        ensemble: the exploration ensemble around each simulator (size 1: the paper).
        trials: the unknowns that take their own value in every trial
            (``[[estimation.trial_parameters]]``), or None (the default: none).
    """

    config: Config
    robot: Robot
    space: EstimationSpace
    ensemble: EnsembleSpec
    trials: TrialSpace | None = None

    @classmethod
    def build(cls, config: Config, robot: Robot | None = None) -> Problem:
        """Resolve a configuration: its robot (built unless given), space and ensemble.

        Raises:
            ConfigError: for an unknown that names nothing in the robot (one line).
            WiringError: for an MJCF robot the network cannot be wired to.
        """
        robot = robot_for(config) if robot is None else robot
        space = estimation_space(config, robot)
        est = config.estimation
        trials = trial_space(est.trial_parameters, est.trial_levels, robot, space.fields)
        return cls(config, robot, space, ensemble_spec(config.exploration, space), trials)

    @property
    def notes(self) -> tuple[str, ...]:
        """One-line warnings about the robot and its unknowns (`eea.robot.contacts`)."""
        fields = [*(self.space.fields or ()), *(self.trials.parameters if self.trials else ())]
        return (*self.robot.notes, *friction_notes(self.robot.model, fields))
