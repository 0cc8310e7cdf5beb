"""Fixtures of the fault probes: a tiny profile on the small real winds of tests/conftest.py."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
import yaml


@pytest.fixture
def tiny_profile(tmp_path: Path, request: pytest.FixtureRequest) -> Callable[..., Path]:
    """A function that writes ``tmp_path/profile.yaml`` and returns its path.

    The profile: 4 robots, 20-step episodes (80 transitions per episode with 4
    environments), 2 evaluation episodes on the 1 test field, results under
    ``tmp_path/results``. Call it as ``tiny_profile(**train)`` with the train keys to
    add or override (``total_timesteps=320, checkpoint_every=80``), and with
    ``wind_dir=`` to point it elsewhere than the small real winds (which are then not
    generated).
    """

    def write(wind_dir: Path | None = None, **train: object) -> Path:
        if wind_dir is None:  # only now: a test with winds of its own never generates them
            wind_dir = request.getfixturevalue("small_wind_dir")
        profile = {
            "profile": "faults",
            "seed": 0,
            "wind_dir": str(wind_dir),
            "results_dir": str(tmp_path / "results"),
            "swarm": {"n": 4, "k": 3, "episode_steps": 20},
            "train": {"num_envs": 4, "learning_starts": 80, "batch_size": 8, "log_every": 80,
                      "val_fields": 1, "eval_every": 0, **train},
            "evaluation": {"episodes": 2, "batch_envs": 2, "n": 4, "k": 3,
                           "table_times": [0, 1]},
        }  # fmt: skip
        path = tmp_path / "profile.yaml"
        path.write_text(yaml.safe_dump(profile))
        return path

    return write
