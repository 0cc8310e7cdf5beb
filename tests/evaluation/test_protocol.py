"""The frozen protocol on real wind fields: dims, shared episodes, bitwise repeats, errors."""

import dataclasses

import numpy as np
import pytest
import xarray as xr
from conftest import EVALUATION, SWARM, write_profile

from windswarm.evaluation import protocol
from windswarm.evaluation.commands import evaluate
from windswarm.swarm import DisturbanceObserver, SwarmConfig, TrackingOnly, load_wind_split

DIMS = ("method", "seed", "episode", "robot", "time")
FIELDS = ("split", "episodes", "batch_envs", "n", "k", "bootstrap_reps", "table_times")


def _setup(small_wind_dir, **changes):
    cfg = protocol.EvalConfig(**{k: v for k, v in EVALUATION.items() if k in FIELDS}, **changes)
    swarm = protocol.protocol_swarm(SwarmConfig(**SWARM), cfg)
    return cfg, swarm, load_wind_split(small_wind_dir, "test")


def test_record_has_the_protocol_dims_and_units(small_wind_dir):
    cfg, swarm, winds = _setup(small_wind_dir)
    ds = protocol.evaluate(TrackingOnly(), swarm, winds, cfg, "tracking")
    for name, (units, _) in protocol.RECORDED.items():
        assert ds[name].dims == DIMS and ds[name].attrs["units"] == units
    assert dict(ds.sizes) == {"method": 1, "seed": 1, "episode": 4, "robot": 9, "time": 30}
    assert ds["reynolds"].dims == ("episode", "time") and float(ds["reynolds"].min()) > 1e5
    assert list(ds["field_id"].values) == winds.ids * 4  # episode i in test field i mod F
    assert float(abs(ds["position_error"].isel(time=0)).max()) == 0.0  # start on target
    assert float(ds["compensation_magnitude"].max()) == 0.0  # tracking only compensates nothing
    assert ds.attrs["protocol"] == protocol.PROTOCOL and ds.attrs["episode_seed"] == (
        protocol.episode_seed(cfg.seed)
    )


def test_classical_evaluation_repeats_bitwise_and_does_not_depend_on_batching(small_wind_dir):
    cfg, swarm, winds = _setup(small_wind_dir)
    a = protocol.evaluate(DisturbanceObserver(), swarm, winds, cfg, "observer")
    b = protocol.evaluate(DisturbanceObserver(), swarm, winds, cfg, "observer")
    xr.testing.assert_identical(a, b)
    # episodes are seeded per episode index, so another batching meets the same episodes
    c = protocol.evaluate(
        DisturbanceObserver(), swarm, winds, dataclasses.replace(cfg, batch_envs=4), "observer"
    )
    xr.testing.assert_allclose(a.drop_attrs(), c.drop_attrs(), rtol=1e-6, atol=1e-9)


def test_every_method_meets_the_same_episodes(eval_files):
    opened = [xr.open_dataset(path) for path in eval_files.values()]
    ref = opened[0]
    for ds in opened[1:]:
        np.testing.assert_array_equal(ds["field_id"], ref["field_id"])
        np.testing.assert_array_equal(ds["reynolds"], ref["reynolds"])
        # the drag at t = 0 (robots at rest) fixes the placement in the field
        np.testing.assert_array_equal(
            ds["drag_magnitude"].isel(time=0, method=0, seed=0),
            ref["drag_magnitude"].isel(time=0, method=0, seed=0),
        )
    for ds in opened:
        ds.close()


def test_a_checkpoint_evaluated_again_gives_identical_numbers(
    eval_profile, checkpoints, eval_files, tmp_path
):
    out = tmp_path / "again.nc"
    argv = ["--config", eval_profile, "--method", "full", "--out", str(out)]
    assert evaluate([*argv, "--checkpoint", str(checkpoints["full", 1])]) == 0
    with xr.open_dataset(out) as again, xr.open_dataset(eval_files["full", 1]) as first:
        xr.testing.assert_identical(again.load(), first.load())
        assert again.attrs["learned"] == 1 and int(again["seed"][0]) == 1
        assert again.attrs["checkpoint_sha256"] and again.attrs["train_n"] == SWARM["n"]
        assert float(again["compensation_magnitude"].max()) > 0  # the policy acts


def test_sensitivity_overrides_and_name(eval_profile, checkpoints, tmp_path):
    out = tmp_path / "n4.nc"
    argv = ["--config", eval_profile, "--method", "full", "--checkpoint"]
    argv += [str(checkpoints["full", 0]), "--n", "4", "--k", "3", "--name", "full_n9_test4"]
    assert evaluate([*argv, "--variables", "position_error", "--out", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.sizes["robot"] == 4 and ds.attrs["k"] == 3 and ds.attrs["n"] == 4
        assert ds.attrs["name"] == "full_n9_test4" and ds.attrs["train_n"] == 9
        assert set(ds.data_vars) == {"position_error", "reynolds", "field_id"}
    assert evaluate([*argv, "--variables", "drag_magnitude", "--out", str(out)]) == 2


def test_command_errors_are_named(eval_profile, checkpoints, small_wind_dir, tmp_path, capsys):
    out = ["--out", str(tmp_path / "x.nc")]
    full = str(checkpoints["full", 0])
    base = ["--config", eval_profile]
    assert evaluate([*base, "--method", "pid", *out]) == 2
    assert "unknown method 'pid'" in capsys.readouterr().err
    assert evaluate([*base, "--method", "full", *out]) == 2
    assert "needs --checkpoint" in capsys.readouterr().err
    assert evaluate([*base, "--method", "oracle", "--checkpoint", full, *out]) == 2
    assert evaluate([*base, "--method", "mlp_base", "--checkpoint", full, *out]) == 2
    assert "holds model 'full', not 'mlp_base'" in capsys.readouterr().err
    # a profile whose sensors differ from the checkpoint's training
    noisy = write_profile(tmp_path / "noisy.yaml", small_wind_dir, swarm={"noise_position": 0.1})
    argv = ["--config", noisy, "--method", "full", "--checkpoint", full, *out]
    assert evaluate(argv) == 2
    assert "swarm.noise_position: trained 0.001, evaluated 0.1" in capsys.readouterr().err
    assert evaluate([*argv, "--allow-swarm-mismatch"]) == 0
    with xr.open_dataset(tmp_path / "x.nc") as ds:
        assert "noise_position" in ds.attrs["swarm_mismatch"]
    bad = write_profile(tmp_path / "bad.yaml", small_wind_dir, evaluation={"ci_unit": "robot"})
    assert evaluate(["--config", bad, "--method", "tracking", *out]) == 2
    assert "evaluation.ci_unit" in capsys.readouterr().err


def test_eval_config_rejects_bad_values():
    with pytest.raises(ValueError, match="not a perfect square"):
        protocol.EvalConfig(n=10)
    with pytest.raises(ValueError, match="evaluation.classical"):
        protocol.EvalConfig(classical=("tracking", "pid"))
    with pytest.raises(ValueError, match="evaluation.episodes"):
        protocol.EvalConfig(episodes=1)
