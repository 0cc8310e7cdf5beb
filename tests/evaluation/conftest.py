"""A tiny profile on real wind fields with two test fields (so that a CI over fields exists),
smoke-trained checkpoints and the evaluation files of a few methods, built once per session."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch
import yaml

torch.set_num_threads(1)

# 3 x 3 teams, 2 s episodes (the small fields hold 8.5 s), 4 episodes (2 starts in each of
# the 2 test fields) in batches of 3
SWARM = {"n": 9, "k": 4, "episode_steps": 30}
EVALUATION = {
    "episodes": 4,
    "batch_envs": 3,
    "n": 9,
    "k": 4,
    "bootstrap_reps": 300,
    "table_times": [0.0, 1.0, 2.0],
}
TRAIN = {
    "total_timesteps": 192,
    "num_envs": 4,
    "learning_starts": 96,
    "batch_size": 8,
    "update_ratio": 0.25,
    "log_every": 96,
    "eval_every": 0,
    "val_fields": 1,  # of the 2 train fields
}


def write_profile(path, wind_dir, **sections) -> str:
    """A profile YAML with the test sections, ``sections`` merged in (dicts update)."""
    profile = {
        "profile": "test",
        "seed": 5,
        "wind_dir": str(wind_dir),
        "results_dir": str(path.parent / "results"),
        "swarm": dict(SWARM),
        "train": dict(TRAIN),
        "evaluation": dict(EVALUATION),
    }
    for key, value in sections.items():
        if isinstance(value, dict):
            profile[key].update(value)
        else:
            profile[key] = value
    path.write_text(yaml.safe_dump(profile))
    return str(path)


@pytest.fixture(scope="session")
def eval_wind_dir(small_wind_config, tmp_path_factory):
    """4 real fluidsim fields (32 x 32, 8.5 s): 2 test, 2 train (one of them validation)."""
    from windswarm.wind.dataset import field_path, write_field, write_index
    from windswarm.wind.generate import simulate_field

    wind = replace(small_wind_config, seed=11, n_fields=4, n_test=2)
    data_dir = tmp_path_factory.mktemp("eval_wind")
    paths = [
        write_field(simulate_field(wind, i), wind, field_path(i, data_dir))
        for i in range(wind.n_fields)
    ]
    write_index(paths, data_dir)
    return data_dir


@pytest.fixture(scope="session")
def eval_profile(eval_wind_dir, tmp_path_factory) -> str:
    return write_profile(tmp_path_factory.mktemp("profile") / "test.yaml", eval_wind_dir)


@pytest.fixture(scope="session")
def checkpoints(eval_profile, tmp_path_factory):
    """Smoke-trained ``full`` (seeds 0, 1) and ``mlp_base`` (seed 0) checkpoints."""
    from windswarm.training.commands import train

    root = tmp_path_factory.mktemp("checkpoints")
    paths = {}
    for model, seed in (("full", 0), ("full", 1), ("mlp_base", 0)):
        out = root / model / f"seed{seed}.pt"
        argv = ["--config", eval_profile, "--model", model, "--seed", str(seed), "--out", str(out)]
        assert train(argv) == 0
        paths[model, seed] = out
    return paths


@pytest.fixture(scope="session")
def eval_files(eval_profile, checkpoints, tmp_path_factory):
    """Evaluation files of tracking, observer, oracle and the checkpoints: {(name, seed): path}."""
    from windswarm.evaluation.commands import evaluate

    root = tmp_path_factory.mktemp("eval")
    files = {}
    for method in ("tracking", "observer", "oracle"):
        out = root / f"{method}.nc"
        assert evaluate(["--config", eval_profile, "--method", method, "--out", str(out)]) == 0
        files[method, 0] = out
    for (model, seed), checkpoint in checkpoints.items():
        out = root / model / f"seed{seed}.nc"
        argv = ["--config", eval_profile, "--method", model, "--checkpoint", str(checkpoint)]
        assert evaluate([*argv, "--out", str(out)]) == 0
        files[model, seed] = out
    return files
