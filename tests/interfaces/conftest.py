"""Fixtures of the interface tests: the real smoke-sized winds of tests/conftest.py."""

from __future__ import annotations

import pytest

from windswarm.swarm.winds import load_wind_split


@pytest.fixture(scope="session")
def train_winds(small_wind_dir):
    """The train split of the small fluidsim fields, as a WindBank."""
    return load_wind_split(small_wind_dir, "train")
