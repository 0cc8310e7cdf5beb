"""``windswarm train`` from a profile, and the ``train`` schema against SACConfig."""

import json

import yaml

from windswarm.training import checkpoint as ckpt


def test_train_command_writes_checkpoint_sidecar_and_curves(tmp_path, small_wind_dir):
    from windswarm.training.commands import train

    profile = {  # real fluidsim fields (tests/conftest.py), 8.5 s: 20-step episodes
        "profile": "test",
        "seed": 3,
        "wind_dir": str(small_wind_dir),
        "results_dir": str(tmp_path / "results"),
        "swarm": {"n": 4, "k": 3, "episode_steps": 20},
        "train": {
            "total_timesteps": 160,
            "num_envs": 4,
            "learning_starts": 80,
            "batch_size": 8,
            "log_every": 80,
            "eval_every": 0,
            "val_fields": 1,  # of the 2 recorded train fields
        },
    }
    config = tmp_path / "p.yaml"
    config.write_text(yaml.safe_dump(profile))
    out = tmp_path / "ck" / "full" / "seed3.pt"
    argv = ["--config", str(config), "--model", "full", "--out", str(out)]
    assert train(argv) == 0
    side = json.loads(ckpt.sidecar_path(out).read_text())
    assert side["train"]["seed"] == 3 and side["profile"]["profile"] == "test"
    assert side["run_name"] == "full__seed3" and side["swarm"]["n"] == 4
    assert side["wind_index_sha256"] == ckpt.sha256_file(small_wind_dir / "index.csv")
    assert (tmp_path / "results" / "train" / "full__seed3.csv").is_file()
    # a second call finds the result and does nothing; --seed overrides the profile
    assert train(argv) == 0
    assert train([*argv[:-1], str(tmp_path / "s1.pt"), "--seed", "1"]) == 0
    assert json.loads(ckpt.sidecar_path(tmp_path / "s1.pt").read_text())["train"]["seed"] == 1
    # a bad model or profile value is a clear error with exit code 2
    assert train([*argv[:3], "nope", *argv[4:]]) == 2
    profile["train"]["aggregation"] = "max"
    config.write_text(yaml.safe_dump(profile))
    assert train([*argv[:-1], str(tmp_path / "bad.pt")]) == 2


def test_train_command_checks_a_checkpoint_that_is_already_there(tmp_path, small_wind_dir, capsys):
    from windswarm.training.commands import train

    profile = {
        "profile": "test",
        "seed": 0,
        "wind_dir": str(small_wind_dir),
        "results_dir": str(tmp_path / "results"),
        "swarm": {"n": 4, "k": 3, "episode_steps": 20},
        "train": {"total_timesteps": 80, "num_envs": 4, "learning_starts": 40, "batch_size": 8,
                  "log_every": 80, "eval_every": 0, "val_fields": 1},
    }  # fmt: skip
    config = tmp_path / "p.yaml"
    config.write_text(yaml.safe_dump(profile))
    out = tmp_path / "full" / "seed0.pt"
    argv = ["--config", str(config), "--model", "full", "--out", str(out)]
    assert train(argv) == 0
    good = out.read_bytes()
    capsys.readouterr()
    # cadence keys do not make a checkpoint stale
    profile["train"].update(log_every=40, eval_every=40, num_threads=2)
    config.write_text(yaml.safe_dump(profile))
    assert train(argv) == 0 and "nothing to do" in capsys.readouterr().err
    # keys that change the weights, the seed and the team do, each named
    profile["train"].update(gamma=0.99)
    config.write_text(yaml.safe_dump(profile))
    assert train([*argv, "--seed", "1", "--k", "2"]) == 1
    err = capsys.readouterr().err
    assert f"{out} was trained with other settings" in err and "--fresh" in err
    for line in ("train.gamma: trained 0.95, profile 0.99", "train.seed: trained 0, profile 1",
                 "swarm.k: trained 3, now 2"):  # fmt: skip
        assert line in err
    assert out.read_bytes() == good  # nothing was overwritten
    # damaged bytes are named, and --fresh trains again
    data = bytearray(good)
    data[-100] ^= 0xFF
    out.write_bytes(data)
    assert train(argv) == 1
    assert f"{out}: the file is damaged or was changed" in capsys.readouterr().err
    assert train([*argv, "--fresh"]) == 0 and ckpt.load_controller(out).name == "full"


def test_untrained_keys_do_not_change_the_weights(tmp_path, winds, swarm_cfg, sac_cfg):
    """The keys train_mismatch leaves out (checkpoint.UNTRAINED_KEYS) leave the weights as is."""
    from dataclasses import replace

    import torch

    from windswarm.training.sac import train

    base = replace(sac_cfg, total_timesteps=480, eval_every=0, checkpoint_every=10**6)
    other = replace(base, log_every=80, eval_every=160, eval_envs=1, checkpoint_every=160,
                    eval_split="test")  # fmt: skip
    assert ckpt.train_mismatch(vars(base), vars(other)) == []
    actors = []
    for i, cfg in enumerate((base, other)):
        out = tmp_path / f"{i}.pt"
        train(cfg, "full", swarm_cfg, out, winds, tmp_path / f"{i}.csv", log=lambda m: None)
        actors.append(torch.load(out, weights_only=False)["state"]["actor"])
    assert all(torch.equal(actors[0][k], actors[1][k]) for k in actors[0])
