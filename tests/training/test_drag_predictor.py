"""Supervised training of the drag predictor on small real fields, its checkpoint and its use
by ``windswarm evaluate --factory``."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import pytest
import torch
import xarray as xr
import yaml

from windswarm.training import checkpoint as ckpt
from windswarm.training.drag_predictor import Args, load_drag_predictor, train

FACTORY = "windswarm.training.drag_predictor:load_drag_predictor"


@pytest.fixture(scope="module")
def profile(small_wind_dir, tmp_path_factory):
    """3 x 3 teams, 2.7 s episodes; of the 2 recorded train fields one is validation."""
    path = tmp_path_factory.mktemp("dp_profile") / "dp.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "profile": "dp-test",
                "seed": 0,
                "wind_dir": str(small_wind_dir),
                "swarm": {"n": 9, "k": 4, "episode_steps": 40},
                "train": {"val_fields": 1},
                "evaluation": {
                    "episodes": 2,
                    "batch_envs": 2,
                    "n": 9,
                    "k": 4,
                    "bootstrap_reps": 50,
                    "table_times": [0.0, 1.0, 2.0],
                },
            }
        )
    )
    return path


def _args(profile, tmp_path, **changes) -> Args:
    base = dict(
        config=str(profile),
        data=str(tmp_path / "data.pt"),
        train_episodes=8,
        val_episodes=4,
        num_envs=4,
        skip_steps=5,
        train_fields=0,
        window=3,
        hidden=16,
        epochs=4,
        batch_size=16,
        stride=1,
    )
    return Args(**{**base, **changes})


def test_training_learns_beyond_the_extrapolation_and_is_deterministic(profile, tmp_path):
    torch.set_num_threads(1)
    first = _args(profile, tmp_path, out=str(tmp_path / "a" / "seed0.pt"))
    summary = train(first)
    # the chosen epoch's validation RMSE is below the extrapolating observer's (the
    # noise of the one-step estimates alone is worth filtering)
    assert summary["best_epoch"] >= 1
    assert summary["val_rmse_N"] < 0.95 * summary["val_rmse_base_N"]
    digest = ckpt.sha256_file(tmp_path / "a" / "seed0.pt")
    again = train(first)  # the same run again, into the same path
    assert again["val_rmse_N"] == summary["val_rmse_N"]
    assert ckpt.sha256_file(tmp_path / "a" / "seed0.pt") == digest  # same seed, same bytes
    sidecar = json.loads((tmp_path / "a" / "seed0.json").read_text())
    assert sidecar["weights_sha256"] == digest
    assert sidecar["model"] == "drag_predictor" and sidecar["train"]["seed"] == 0
    controller = load_drag_predictor(tmp_path / "a" / "seed0.pt")
    assert controller.name == "drag_predictor" and controller.learned


def test_the_ablation_sees_no_neighbours_and_evaluates_through_the_factory(profile, tmp_path):
    out = tmp_path / "drag_predictor_noneigh" / "seed1.pt"
    args = _args(profile, tmp_path, seed=1, neighbours=False, epochs=1, out=str(out))
    train(dataclasses.replace(args, train_episodes=4, val_episodes=2))
    controller = load_drag_predictor(out)
    assert controller.name == "drag_predictor_noneigh" and controller.train_seed == 1
    assert not controller.model.arch.neighbours
    record = tmp_path / "eval.nc"
    cmd = [sys.executable, "-m", "windswarm", "evaluate", "--config", str(profile)]
    cmd += ["--factory", FACTORY, "--checkpoint", str(out), "--out", str(record)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(record) as ds:
        assert ds.attrs["method"] == "drag_predictor_noneigh"
        assert int(ds.attrs["learned"]) == 1 and ds["seed"].values.tolist() == [1]
        assert float(ds["position_error"].max()) > 0


def test_a_damaged_checkpoint_is_refused_naming_the_file(profile, tmp_path):
    out = tmp_path / "c" / "seed0.pt"
    train(_args(profile, tmp_path, epochs=1, train_episodes=4, val_episodes=2, out=str(out)))
    data = bytearray(out.read_bytes())
    data[-100] ^= 0xFF
    out.write_bytes(bytes(data))
    with pytest.raises(ckpt.CheckpointError, match="seed0.pt"):
        load_drag_predictor(out)
