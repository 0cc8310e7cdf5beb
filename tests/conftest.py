"""Shared fixtures: small real wind fields generated once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from windswarm.wind.config import WindConfig

SMALL_WIND = WindConfig(
    seed=7,
    n_fields=3,
    n_test=1,
    sim_grid=32,
    store_grid=32,
    spinup=1.0,
    window=8.0,
    margin=0.5,
    steps_per_frame=8,
)


@pytest.fixture(scope="session")
def small_wind_config() -> WindConfig:
    return SMALL_WIND


@pytest.fixture(scope="session")
def small_wind_dir(tmp_path_factory) -> Path:
    """A data directory with 3 real fluidsim fields (32 x 32, 8.5 s), index and SHA256SUMS."""
    from windswarm.wind.dataset import field_path, write_field, write_index
    from windswarm.wind.generate import simulate_field

    data_dir = tmp_path_factory.mktemp("wind")
    paths = []
    for field_id in range(SMALL_WIND.n_fields):
        result = simulate_field(SMALL_WIND, field_id)
        paths.append(write_field(result, SMALL_WIND, field_path(field_id, data_dir)))
    write_index(paths, data_dir)
    return data_dir
