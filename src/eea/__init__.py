"""eea: the estimation-exploration algorithm of Bongard & Lipson (2004).

Co-evolve a robot's controller and its simulator so that controllers evolved in
simulation transfer to the target robot after a handful of target trials.

This module is the public facade: it re-exports the names a user needs from the layers
(docs/architecture.md), lowest first: `eea.robot`, `eea.rollout`, `eea.search`,
`eea.config`, `eea.cycle`, `eea.runs`, `eea.study`, `eea.outputs`, `eea.cli`. No layer
imports it.
"""

from __future__ import annotations

from eea.config import Config, config_toml, load_config
from eea.cycle.algorithm import run_cycle
from eea.cycle.estimation import estimate
from eea.cycle.exploration import explore
from eea.cycle.metrics import forward_distance, rolling_mean_fitness
from eea.cycle.problem import Problem
from eea.cycle.record import PassRecord
from eea.cycle.trial import Recording, Target
from eea.errors import ConfigError, EeaError, RunDirError
from eea.robot.build import build_robot, robot_for
from eea.robot.model import Robot
from eea.robot.simparams import EstimationSpace, SimParams
from eea.robot.spec import RobotSpec
from eea.rollout import CEngine, NumpyEngine, RolloutResult, apply_lags, make_engine
from eea.runs.targets import SimulatedTarget, TargetSpec, load_target
from eea.search.ga import GASettings, GeneticAlgorithm
from eea.version import __version__

__all__ = [
    "Config",
    "ConfigError",
    "EeaError",
    "EstimationSpace",
    "GASettings",
    "GeneticAlgorithm",
    "CEngine",
    "NumpyEngine",
    "make_engine",
    "PassRecord",
    "Problem",
    "Recording",
    "Robot",
    "RobotSpec",
    "RolloutResult",
    "RunDirError",
    "SimParams",
    "SimulatedTarget",
    "Target",
    "TargetSpec",
    "__version__",
    "apply_lags",
    "build_robot",
    "robot_for",
    "config_toml",
    "estimate",
    "explore",
    "forward_distance",
    "load_config",
    "load_target",
    "rolling_mean_fitness",
    "run_cycle",
]
