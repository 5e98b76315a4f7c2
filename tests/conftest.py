"""Shared fixtures: robots are loaded once per test session (loading parses URDFs)."""

import numpy as np
import pytest

import nsmo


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
