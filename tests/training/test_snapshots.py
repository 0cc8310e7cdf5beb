"""Budget snapshots: a snapshot of a longer run is the shorter run (the budget study's premise)."""

from dataclasses import replace

import pytest
import torch

from windswarm.training import checkpoint as ckpt
from windswarm.training.sac import SACConfig, snapshot_path, train


def _weights(path):
    state = torch.load(path, map_location="cpu", weights_only=False)
    return {k: v for k, v in state["state"].items() if k in ("actor", "qf1", "qf2")}


def test_a_snapshot_has_the_weights_of_the_run_that_stops_there(
    tmp_path, winds, swarm_cfg, sac_cfg
):
    quiet = lambda m: None  # noqa: E731
    short = replace(sac_cfg, total_timesteps=640, checkpoint_every=320, eval_every=0)
    long = replace(short, total_timesteps=1280, snapshots=(640,))
    train(short, "full", swarm_cfg, tmp_path / "a.pt", winds, tmp_path / "a.csv", log=quiet)
    train(long, "full", swarm_cfg, tmp_path / "b.pt", winds, tmp_path / "b.csv", log=quiet)
    snap = snapshot_path(tmp_path / "b.pt", 640)
    assert snap == tmp_path / "b.step640.pt" and snap.exists()
    a, b, final = _weights(tmp_path / "a.pt"), _weights(snap), _weights(tmp_path / "b.pt")
    assert a.keys() == b.keys() and a
    for net in a:
        for name, tensor in a[net].items():
            assert torch.equal(tensor, b[net][name]), f"{net}.{name}"
    # and the run went on learning after it
    assert any(not torch.equal(a["actor"][k], final["actor"][k]) for k in a["actor"])
    side = ckpt.load_checkpoint(snap)
    assert side["global_step"] == 640


def test_snapshots_outside_the_run_are_refused_by_name():
    with pytest.raises(ValueError, match=r"train.snapshots: \[5000\]"):
        SACConfig(total_timesteps=1000, snapshots=(500, 5000))
