"""Shared fixtures: robots are loaded once per test session (loading parses URDFs). Shared test data is in
``_shared.py`` beside this file, which this puts on the import path."""

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import nsmo

sys.path.insert(0, str(Path(__file__).resolve().parent))

# Property tests draw the same examples on every run, so CI is reproducible; `pytest --hypothesis-profile=explore`
# draws new ones (and more) to look for bugs.
settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=300)
settings.load_profile("default")


@pytest.fixture(scope="session")
def paper_arm() -> nsmo.Robot:
    return nsmo.load_robot("paper_2dof")


@pytest.fixture(scope="session")
def ur5() -> nsmo.Robot:
    return nsmo.load_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> nsmo.Robot:
    return nsmo.load_robot("panda")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
