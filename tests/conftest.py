"""Tiny shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from eea.config import Config, from_dict
from eea.robot.build import build_robot
from eea.robot.model import Robot
from eea.rollout import CEngine, NumpyEngine, load_error


@pytest.fixture(scope="session")
def robot() -> Robot:
    return build_robot()


ENGINE_NAMES = ["numpy"] + ([] if load_error() else ["c"])


def make(name: str, threads: int = 1):
    return CEngine(threads) if name == "c" else NumpyEngine(threads)


@pytest.fixture(scope="session", params=ENGINE_NAMES)
def engine(request):
    """Each available engine in turn: every engine must pass the same tests."""
    return make(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def tiny_config():
    """A factory of configurations small enough for a test."""
    return make_tiny_config


def make_tiny_config(**sections: dict) -> Config:
    """A configuration small enough for a test: 2 passes, populations 8, 2 generations."""
    raw: dict[str, dict] = {
        "run": {"passes": 2, "seed": 7, "threads": 1},
        "exploration": {"population": 8, "generations": 2, "steps": 60},
        "estimation": {"population": 8, "generations": 2},
    }
    for name, values in sections.items():
        raw.setdefault(name, {}).update(values)
    return from_dict(raw)
