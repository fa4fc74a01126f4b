"""eea: the estimation-exploration algorithm of Bongard & Lipson (2004).

Co-evolve a robot's controller and its simulator so that controllers evolved in
simulation transfer to the target robot after a handful of target trials.
"""

from __future__ import annotations

__version__ = "0.4.0"

from eea.algorithm import PassRecord, estimate, explore, run_cycle
from eea.config import Config, config_toml, load_config
from eea.errors import ConfigError, EeaError, RunDirError
from eea.ga import GASettings, GeneticAlgorithm
from eea.metrics import forward_distance, rolling_mean_fitness
from eea.robot import Robot, RobotSpec, build_robot, robot_for
from eea.rollout import CEngine, NumpyEngine, RolloutResult, apply_lags, make_engine
from eea.simparams import EstimationSpace, SimParams
from eea.target import Recording, SimulatedTarget, Target, TargetSpec, load_target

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
