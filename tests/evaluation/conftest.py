"""A tiny profile on the session's real wind fields, a smoke-trained checkpoint and the
evaluation files of a few methods, built once per session."""

from __future__ import annotations

import pytest
import torch
import yaml

torch.set_num_threads(1)

# 3 x 3 teams, 2 s episodes (the small fields hold 8.5 s), 4 episodes in batches of 3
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
def eval_profile(small_wind_dir, tmp_path_factory) -> str:
    return write_profile(tmp_path_factory.mktemp("profile") / "test.yaml", small_wind_dir)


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
