"""SAC end to end on a tiny team: learning, checkpoints, resume, architecture checks, NaN."""

import csv
import json
import re
from dataclasses import replace

import pytest
import torch

from windswarm.swarm.env import SwarmEnv
from windswarm.training import checkpoint as ckpt
from windswarm.training.checkpoint import load_controller
from windswarm.training.sac import train
from windswarm.wind.sampler import WindBank


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_smoke_training_raises_the_return_and_writes_a_checkpoint_that_loads(
    tmp_path, winds, swarm_cfg, sac_cfg
):
    out = tmp_path / "full" / "seed0.pt"
    result = train(sac_cfg, "full", swarm_cfg, out, winds, tmp_path / "c.csv", log=lambda m: None)
    assert result["global_step"] == sac_cfg.total_timesteps
    returns = [float(r["charts/episode_return"]) for r in _rows(tmp_path / "c.csv")]
    assert len(returns) == 8  # one per episode of 4 x 40 transitions
    # episode 1 is uniform random actions; the last two are the learned policy's
    assert sum(returns[-2:]) / 2 > returns[0] + 0.5 * abs(returns[0])
    side = json.loads(ckpt.sidecar_path(out).read_text())
    assert side["weights_sha256"] == ckpt.sha256_file(out) and side["complete"]
    assert side["global_step"] == sac_cfg.total_timesteps and side["train"]["seed"] == 0
    for key in ("git_commit", "wall_time_s", "swarm", "arch", "updates"):
        assert key in side
    assert not ckpt.resume_paths(out)[0].exists()  # periodic saves are cleaned up
    # the checkpoint loads as a controller and runs in the simulator within the bound
    controller = load_controller(out)
    env = SwarmEnv(swarm_cfg, winds("test"), 2, seed=9)
    obs = env.reset()
    controller.reset(env)
    force = controller(obs)
    assert force.shape == (2, 4, 2) and force.abs().max() <= env.force_bound


class Killed(Exception):
    pass


@pytest.mark.parametrize("model", ["full", "residual_dob"])
def test_resumed_run_continues_at_the_saved_step_and_matches_an_uninterrupted_one(
    tmp_path, winds, swarm_cfg, sac_cfg, model
):
    cfg = replace(sac_cfg, total_timesteps=640, checkpoint_every=320, eval_every=320)
    quiet = lambda m: None  # noqa: E731
    train(cfg, model, swarm_cfg, tmp_path / "a.pt", winds, tmp_path / "a.csv", log=quiet)

    def kill_after_first_save(message):
        if message.startswith("saved"):
            raise Killed(message)

    with pytest.raises(Killed, match="at global step 320"):
        train(
            cfg,
            model,
            swarm_cfg,
            tmp_path / "b.pt",
            winds,
            tmp_path / "b.csv",
            log=kill_after_first_save,
        )
    assert not (tmp_path / "b.pt").exists() and ckpt.resume_paths(tmp_path / "b.pt")[0].exists()
    lines = []
    train(cfg, model, swarm_cfg, tmp_path / "b.pt", winds, tmp_path / "b.csv", log=lines.append)
    assert lines[0] == f"resumed {tmp_path / 'b.resume.pt'} at global step 320"
    steps = [int(r["global_step"]) for r in _rows(tmp_path / "b.csv")]
    assert steps == [160, 320, 480, 640]  # no row lost, none repeated
    # same seed, same numbers: the resumed run's file is byte-identical to the uninterrupted one
    assert ckpt.sha256_file(tmp_path / "a.pt") == ckpt.sha256_file(tmp_path / "b.pt")
    keep = ("charts/episode_return", "losses/qf_loss", "charts/eval_position_error")
    a_rows, b_rows = _rows(tmp_path / "a.csv"), _rows(tmp_path / "b.csv")
    assert [[r[k] for k in keep] for r in a_rows] == [[r[k] for k in keep] for r in b_rows]


def test_checkpoint_of_another_architecture_fails_with_a_clear_message(
    tmp_path, winds, swarm_cfg, sac_cfg
):
    cfg = replace(sac_cfg, total_timesteps=160, eval_every=0)
    out = tmp_path / "mlp.pt"
    train(cfg, "mlp_base", swarm_cfg, out, winds, tmp_path / "c.csv", log=lambda m: None)
    from windswarm.agents.registry import architecture

    with pytest.raises(ckpt.CheckpointError) as err:
        ckpt.load_actor(out, architecture("full", 7))
    message = str(err.value)
    assert str(out) in message and "'mlp_base'" in message and "'full'" in message
    assert re.search(r"encoder: checkpoint has 'mlp', expected 'gcnn'", message)
    # resuming a run of another model from its periodic save fails the same way
    resume = ckpt.resume_paths(tmp_path / "x.pt")[0]
    out.rename(resume)
    with pytest.raises(ckpt.CheckpointError, match=re.escape(str(resume))):
        train(cfg, "full", swarm_cfg, tmp_path / "x.pt", winds, tmp_path / "x.csv")


def test_nan_in_a_wind_field_stops_training_naming_the_file_and_the_frame(
    tmp_path, winds, swarm_cfg, sac_cfg
):
    good = winds("train")
    data = good.data.clone()
    data[1, 2:, 0] = float("nan")  # field id 12: u turns NaN from frame 2 (t = 5 s) on
    # a bank built in memory: the file loader (WindBank.from_files) refuses such a file
    bad = WindBank(data, good.t0, good.dt, good.lx, good.ly, ids=[11, 12, 13])
    splits = {"train": bad, "test": winds("test")}
    cfg = replace(sac_cfg, eval_every=0)
    with pytest.raises(FloatingPointError) as err:
        train(
            cfg,
            "full",
            swarm_cfg,
            tmp_path / "n.pt",
            splits.get,
            tmp_path / "n.csv",
            log=lambda m: None,
        )
    message = str(err.value)
    assert "wind field id 12 (file wind_012.nc), frame 2 (t = 5 s)" in message, message
    assert re.search(r"non-finite wind: u sampled at t = [\d.]+ s", message), message
    assert re.search(r"at global step \d+", message) and "reward" not in message, message
    assert not (tmp_path / "n.pt").exists()


def test_nan_in_the_actor_weights_mid_run_names_the_network(
    tmp_path, winds, swarm_cfg, sac_cfg, monkeypatch
):
    from windswarm.training import sac

    update = sac.SACLearner.update

    def update_then_break_the_actor(self, data, rng, updates, step):
        out = update(self, data, rng, updates, step)
        if updates == 40:  # a weight of the actor turns NaN, as after a diverged step
            with torch.no_grad():
                self.actor.decoder[0].weight[3, 5] = float("nan")
        return out

    monkeypatch.setattr(sac.SACLearner, "update", update_then_break_the_actor)
    cfg = replace(sac_cfg, eval_every=0)
    with pytest.raises(FloatingPointError) as err:
        train(cfg, "full", swarm_cfg, tmp_path / "a.pt", winds, tmp_path / "a.csv", log=print)
    message = str(err.value)
    assert "the network weights are non-finite (actor.decoder.0.weight)" in message, message
    assert re.search(r"non-finite actions of the actor.* at global step \d+", message), message
    assert "simulator" not in message and not (tmp_path / "a.pt").exists()


def test_network_initialisation_follows_the_seed(tmp_path, winds, swarm_cfg, sac_cfg):
    cfg = replace(sac_cfg, total_timesteps=160, eval_every=0)
    for seed in (0, 1):
        train(
            replace(cfg, seed=seed),
            "full",
            swarm_cfg,
            tmp_path / f"s{seed}.pt",
            winds,
            tmp_path / f"s{seed}.csv",
            log=lambda m: None,
        )
    a = torch.load(tmp_path / "s0.pt", weights_only=False)["state"]["actor"]
    b = torch.load(tmp_path / "s1.pt", weights_only=False)["state"]["actor"]
    assert not all(torch.equal(a[k], b[k]) for k in a)
