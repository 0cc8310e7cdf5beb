"""Damaged, non-finite and stale checkpoints are refused, naming the file, tensor or key.

Every case works on real files in a temporary folder: copies of the shipped
``checkpoints/full/seed0.pt`` (never the committed file itself) with a byte flipped,
NaN weights written to disk, an interrupted save, a profile with another ``train``
section. ``windswarm evaluate`` refuses before it reads any wind, so no wind is needed.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil

import pytest
import torch
import yaml

from windswarm.cli import main as cli
from windswarm.config import CONFIG_DIR, PROJECT_ROOT, load_config, section
from windswarm.training import checkpoint as ckpt
from windswarm.training.sac import SACConfig

SHIPPED = PROJECT_ROOT / "checkpoints"
TENSOR = "encoder.layers.0.linear.weight"  # of the actor: its first element is flipped


@pytest.fixture
def copy(tmp_path):
    """A copy of the shipped full model, seed 0 (.pt and sidecar)."""
    for ext in (".pt", ".json"):
        shutil.copy(SHIPPED / "full" / f"seed0{ext}", tmp_path / f"seed0{ext}")
    return tmp_path / "seed0.pt"


def _evaluate(capsys, checkpoint, config=CONFIG_DIR / "default.yaml", *extra):
    out = checkpoint.parent / "eval.nc"
    argv = ["evaluate", "--config", str(config), "--method", "full"]
    code = cli([*argv, "--checkpoint", str(checkpoint), "--out", str(out), *extra])
    assert not out.exists()
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    "flip, value",
    [((3, 0x40), "exponent"), ((2, 0x40), "mantissa")],  # little-endian float32 bytes
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_a_flipped_bit_in_the_weights_is_refused_at_load(copy, capsys, flip, value):
    data = bytearray(copy.read_bytes())
    weight = torch.load(copy, weights_only=False)["state"]["actor"][TENSOR]
    offset = data.find(weight.numpy().tobytes())
    assert offset > 0
    byte, mask = flip
    data[offset + byte] ^= mask
    copy.write_bytes(data)
    flipped = torch.load(copy, weights_only=False)["state"]["actor"][TENSOR].flatten()[0]
    original = weight.flatten()[0]
    if value == "exponent":  # a value of order 1e37: NaN errors downstream
        assert abs(flipped) > 1e30
    else:  # the top mantissa bit: a finite value off by less than itself, silently different
        assert torch.isfinite(flipped) and 0 < abs(flipped - original) < abs(original)
    with pytest.raises(ckpt.CheckpointError, match="damaged or was changed") as err:
        ckpt.load_controller(copy)
    assert str(copy) in str(err.value) and str(ckpt.sidecar_path(copy)) in str(err.value)
    code, message = _evaluate(capsys, copy)
    assert code == 2 and f"{copy}: the file is damaged or was changed" in message


def test_the_pristine_copy_loads(copy):
    controller = ckpt.load_controller(copy)
    assert controller.name == "full"


def test_a_missing_sidecar_is_named(copy):
    ckpt.sidecar_path(copy).unlink()
    with pytest.raises(ckpt.CheckpointError, match=f"{copy}: its sidecar .* is missing"):
        ckpt.load_controller(copy)


def test_non_finite_weights_on_disk_are_refused_naming_file_and_tensor(copy, capsys):
    # a checkpoint written with NaN weights (by an older windswarm, which saved them)
    payload = torch.load(copy, weights_only=False)
    payload["state"]["actor"][TENSOR][0, 0] = float("nan")
    payload["state"]["actor"]["decoder.4.bias"][:] = float("inf")
    torch.save(payload, copy)
    sidecar = json.loads(ckpt.sidecar_path(copy).read_text())
    sidecar["weights_sha256"] = ckpt.sha256_file(copy)  # the bytes are as written
    ckpt.sidecar_path(copy).write_text(json.dumps(sidecar))
    with pytest.raises(ckpt.CheckpointError) as err:
        ckpt.load_controller(copy)
    message = str(err.value)
    assert f"actor.{TENSOR} (1 of 1024 non-finite)" in message
    assert "actor.decoder.4.bias (4 of 4 non-finite)" in message
    code, message = _evaluate(capsys, copy)
    assert code == 2 and str(copy) in message and f"actor.{TENSOR}" in message


def test_save_refuses_non_finite_tensors_and_keeps_the_previous_file(tmp_path):
    path = tmp_path / "run.resume.pt"
    net = torch.nn.Linear(3, 2)
    arch = {"name": "toy"}
    ckpt.save_checkpoint(path, arch=arch, state={"actor": net.state_dict()}, global_step=1,
                         complete=False, meta={})  # fmt: skip
    before = path.read_bytes(), ckpt.sidecar_path(path).read_bytes()
    with torch.no_grad():
        net.weight[1, 2] = float("nan")
    with pytest.raises(ckpt.CheckpointError) as err:
        ckpt.save_checkpoint(path, arch=arch, state={"actor": net.state_dict()}, global_step=2,
                             complete=False, meta={})  # fmt: skip
    message = str(err.value)
    assert str(path) in message and "actor.weight (1 of 6 non-finite)" in message
    assert "global step 2" in message and "actor.bias" not in message
    assert (path.read_bytes(), ckpt.sidecar_path(path).read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.resume.json", path.name]


def test_a_save_killed_between_sidecar_and_rename_leaves_a_pair_that_loads(tmp_path, monkeypatch):
    path = tmp_path / "run.resume.pt"
    arch = {"name": "toy"}
    state = {"actor": torch.nn.Linear(3, 2).state_dict()}
    ckpt.save_checkpoint(path, arch=arch, state=state, global_step=1, complete=False, meta={})
    first = path.read_bytes()

    real = os.replace

    def dies_at_the_rename(src, dst):
        if str(dst) == str(path):
            raise KeyboardInterrupt  # the process stops after the sidecar is written
        return real(src, dst)

    monkeypatch.setattr(ckpt.os, "replace", dies_at_the_rename)
    with pytest.raises(KeyboardInterrupt):
        ckpt.save_checkpoint(path, arch=arch, state=state, global_step=2, complete=False, meta={})
    monkeypatch.undo()
    sidecar = json.loads(ckpt.sidecar_path(path).read_text())
    assert sidecar["global_step"] == 2 and path.read_bytes() == first  # new sidecar, old .pt
    assert ckpt.load_checkpoint(path)["global_step"] == 1  # the previous save, checked
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def _default_train():
    return dataclasses.asdict(section(load_config(CONFIG_DIR / "default.yaml"), "train", SACConfig))


def test_every_shipped_checkpoint_matches_the_default_profiles_train_section():
    profile = _default_train()
    from windswarm.agents.registry import MODELS

    # the SAC models' sidecars (a drag predictor's has its own train section)
    sidecars = [
        p
        for p in sorted(SHIPPED.glob("*/seed*.json"))
        if json.loads(p.read_text()).get("model") in MODELS
    ]
    assert len(sidecars) >= 29
    stale = {
        str(p.relative_to(SHIPPED)): ckpt.train_mismatch(
            json.loads(p.read_text())["train"], profile, frozenset({"seed"})
        )
        for p in sidecars
    }
    assert {name: keys for name, keys in stale.items() if keys} == {}


def test_train_mismatch_names_the_keys_that_change_the_weights_only():
    profile = _default_train()
    trained = {**profile, "gamma": 0.9, "eval_every": 1, "log_every": 7, "num_threads": 2}
    assert ckpt.train_mismatch(trained, profile) == ["train.gamma: trained 0.9, profile 0.95"]
    # a key newer than a sidecar compares with the value every run before it had
    assert ckpt.train_mismatch({"gamma": 0.95}, {"gamma": 0.95, "val_fields": 0}) == []
    assert ckpt.train_mismatch({}, {"val_fields": 5}) == ["train.val_fields: trained 0, profile 5"]
    assert ckpt.train_mismatch({}, {"new": 1}) == ["train.new: trained (not recorded), profile 1"]


def test_evaluate_refuses_a_stale_checkpoint_naming_the_keys(copy, capsys, tmp_path):
    profile = yaml.safe_load((CONFIG_DIR / "default.yaml").read_text())
    profile["train"].update(gamma=0.99, total_timesteps=86400, log_every=1800)
    config = tmp_path / "changed.yaml"
    config.write_text(yaml.safe_dump(profile))
    code, message = _evaluate(capsys, copy, config)
    assert code == 2 and f"{copy} is stale" in message
    assert "train.gamma: trained 0.95, profile 0.99" in message
    assert "train.total_timesteps: trained 43200, profile 86400" in message
    assert "log_every" not in message and "--allow-train-mismatch" in message
