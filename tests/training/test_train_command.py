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
