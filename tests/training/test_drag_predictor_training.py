"""Supervised training of the drag predictor on small real wind banks, its checkpoint, and
the checkpoint's controller in the frozen protocol."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import torch
import yaml

from windswarm.evaluation.protocol import EvalConfig, evaluate
from windswarm.swarm.config import SwarmConfig
from windswarm.training import checkpoint as ckpt
from windswarm.training.drag_predictor import Args, load_drag_predictor, train

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "swarm"))
from swarm_banks import varying_bank  # noqa: E402

SWARM = {"n": 9, "k": 4, "episode_steps": 40}


@pytest.fixture(scope="module")
def banks():
    # smooth fields that change in time, up to ~5 m/s (tests/swarm/swarm_banks.py)
    return {"train": varying_bank(fields=3, seed=0), "val": varying_bank(fields=2, seed=1)}


@pytest.fixture(scope="module")
def profile(tmp_path_factory):
    """3 x 3 teams, 2.7 s episodes at the paper's sensor noise."""
    path = tmp_path_factory.mktemp("dp_profile") / "dp.yaml"
    profile = {"profile": "dp-test", "seed": 0, "wind_dir": str(path.parent), "swarm": SWARM}
    path.write_text(yaml.safe_dump(profile))
    return path


def _args(profile, tmp_path, **changes) -> Args:
    base = dict(
        config=str(profile),
        data=str(tmp_path / "data.pt"),
        train_episodes=8,
        val_episodes=4,
        num_envs=4,
        skip_steps=5,
        window=3,
        hidden=16,
        epochs=4,
        batch_size=16,
        stride=1,
    )
    return Args(**{**base, **changes})


def test_training_learns_beyond_the_extrapolation_and_is_deterministic(profile, banks, tmp_path):
    torch.set_num_threads(1)
    args = _args(profile, tmp_path, out=str(tmp_path / "a" / "seed0.pt"))
    summary = train(args, banks)
    # the chosen epoch's validation RMSE is below the extrapolating observer's (the noise
    # of the one-step estimates alone is worth filtering)
    assert summary["best_epoch"] >= 1
    assert summary["val_rmse_N"] < 0.95 * summary["val_rmse_base_N"]
    digest = ckpt.sha256_file(tmp_path / "a" / "seed0.pt")
    again = train(args, banks)  # the same run again, into the same path
    assert again["val_rmse_N"] == summary["val_rmse_N"]
    assert ckpt.sha256_file(tmp_path / "a" / "seed0.pt") == digest  # same seed, same bytes
    sidecar = json.loads((tmp_path / "a" / "seed0.json").read_text())
    assert sidecar["weights_sha256"] == digest
    assert sidecar["model"] == "drag_predictor" and sidecar["train"]["seed"] == 0
    controller = load_drag_predictor(tmp_path / "a" / "seed0.pt")
    assert controller.name == "drag_predictor" and controller.learned


def test_the_ablation_checkpoint_runs_the_frozen_protocol(profile, banks, tmp_path):
    out = tmp_path / "drag_predictor_noneigh" / "seed1.pt"
    args = _args(profile, tmp_path, seed=1, neighbours=False, epochs=1, out=str(out))
    train(args, banks)
    controller = load_drag_predictor(out)  # what `windswarm evaluate --factory` calls
    assert controller.name == "drag_predictor_noneigh" and controller.train_seed == 1
    assert not controller.model.arch.neighbours
    cfg = EvalConfig(episodes=4, batch_envs=4, n=9, k=4, split="val")
    ds = evaluate(controller, SwarmConfig(**SWARM), banks["val"], cfg, controller.name, 1)
    assert ds.attrs["method"] == "drag_predictor_noneigh" and ds.attrs["learned"] == 1
    assert ds["seed"].values.tolist() == [1]
    assert 0 < float(ds["position_error"].max()) < 0.5  # compensates: stays near its target


def test_a_damaged_checkpoint_is_refused_naming_the_file(profile, banks, tmp_path):
    out = tmp_path / "c" / "seed0.pt"
    train(_args(profile, tmp_path, epochs=1, train_episodes=4, val_episodes=2, out=str(out)), banks)
    data = bytearray(out.read_bytes())
    data[-100] ^= 0xFF
    out.write_bytes(bytes(data))
    with pytest.raises(ckpt.CheckpointError, match="seed0.pt"):
        load_drag_predictor(out)
