"""The frozen protocol on real wind fields: dims, shared episodes, bitwise repeats, errors."""

import dataclasses
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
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
        assert set(ds.data_vars) == {"position_error", "reynolds", "field_id", "start_x", "start_y"}
    assert evaluate([*argv, "--variables", "drag_magnitude", "--out", str(out)]) == 2


def test_several_team_sizes_in_one_call_equal_one_call_each(
    eval_profile, checkpoints, tmp_path, capsys
):
    argv = ["--config", eval_profile, "--method", "full", "--checkpoint"]
    argv += [str(checkpoints["full", 0]), "--variables", "position_error"]
    sweep = [tmp_path / "sweep4.nc", tmp_path / "sweep9.nc"]
    names = ["--name", "full_test4", "full_test9"]
    assert evaluate([*argv, "--n", "4", "9", *names, "--out", *map(str, sweep)]) == 0
    for n, path in zip((4, 9), sweep, strict=True):
        alone = tmp_path / f"alone{n}.nc"
        assert evaluate([*argv, "--n", str(n), "--name", f"full_test{n}", "--out", str(alone)]) == 0
        with xr.open_dataset(path) as a, xr.open_dataset(alone) as b:
            assert a.sizes["robot"] == n and a.attrs["name"] == f"full_test{n}"
            xr.testing.assert_identical(a.load(), b.load())
    capsys.readouterr()
    # every team size needs its own file and name
    assert evaluate([*argv, "--n", "4", "9", "--out", str(sweep[0])]) == 2
    assert "2 team size(s) (--n) need as many --out" in capsys.readouterr().err
    assert evaluate([*argv, "--n", "4", "9", "--name", "a", "--out", *map(str, sweep)]) == 2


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


def test_each_field_holds_equally_many_episodes_from_distinct_starts(eval_files, small_wind_dir):
    with xr.open_dataset(eval_files["tracking", 0]) as ds:
        fields = ds["field_id"].values
        start = np.stack([ds["start_x"].values, ds["start_y"].values], axis=1)  # m
    assert sorted(np.unique(fields, return_counts=True)[1]) == [2, 2]  # 2 fields x 2 starts
    for f in np.unique(fields):
        a, b = start[fields == f]
        assert np.linalg.norm(a - b) > 0.05  # distinct starts in one field, m
    # a count of episodes that does not split evenly over the fields is refused
    cfg, swarm, winds = _setup(small_wind_dir)
    two = load_wind_split(small_wind_dir, "train")  # 2 fields
    with pytest.raises(ValueError, match="multiple of the 2 fields"):
        protocol.evaluate(TrackingOnly(), swarm, two, dataclasses.replace(cfg, episodes=3), "t")


# ---- controllers of your own: by import path, and a network of your own through a factory

EXAMPLE = Path(__file__).resolve().parents[2] / "code" / "examples" / "custom_controller.py"
FACTORY = '''
from pathlib import Path

import torch

from windswarm.swarm.controllers import CompensationController


class LinearPolicy(CompensationController):
    """A network that is not in agents/registry.py: one linear layer on the node state."""

    name, label, learned = "linear_policy", "Linear policy", True

    def __init__(self, layer, train_seed):
        self.layer, self.train_seed = layer, train_seed

    def __call__(self, obs):
        return torch.tanh(self.layer(obs.features)) * self.bound


def build(checkpoint: Path) -> LinearPolicy:
    saved = torch.load(checkpoint)
    layer = torch.nn.Linear(7, 2)
    layer.load_state_dict(saved["state"])
    return LinearPolicy(layer, saved["seed"])
'''


def test_a_controller_defined_outside_the_package_is_evaluated_and_labelled(
    eval_profile, eval_files, tmp_path
):
    out = tmp_path / "half.nc"
    argv = ["--config", eval_profile, "--method", f"{EXAMPLE}:HalfObserver", "--out", str(out)]
    assert evaluate(argv) == 0
    with xr.open_dataset(out) as ds, xr.open_dataset(eval_files["tracking", 0]) as tracking:
        # classical, as its class declares, whatever its name
        assert ds.attrs["learned"] == 0 and ds.attrs["name"] == "half_observer"
        assert ds.attrs["label"] == "Half observer (example)"
        assert ds.attrs["controller"].endswith("custom_controller.py:HalfObserver")
        np.testing.assert_array_equal(ds["reynolds"], tracking["reynolds"])  # same episodes
        assert float(ds["position_error"].mean()) < float(tracking["position_error"].mean())


def test_a_network_of_your_own_through_a_factory(eval_profile, tmp_path, monkeypatch, capsys):
    import torch

    (tmp_path / "my_network.py").write_text(FACTORY)
    monkeypatch.syspath_prepend(str(tmp_path))
    layer = torch.nn.Linear(7, 2)
    torch.nn.init.zeros_(layer.weight)
    torch.nn.init.constant_(layer.bias, 0.1)
    torch.save({"state": layer.state_dict(), "seed": 4}, tmp_path / "linear.pt")
    out = tmp_path / "linear.nc"
    argv = ["--config", eval_profile, "--factory", "my_network:build", "--out", str(out)]
    assert evaluate([*argv, "--checkpoint", str(tmp_path / "linear.pt")]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["learned"] == 1 and ds.attrs["name"] == "linear_policy"
        assert int(ds["seed"][0]) == 4 and ds.attrs["checkpoint_sha256"]
        assert float(ds["compensation_magnitude"].max()) > 0
    assert evaluate(argv) == 2
    assert "needs --checkpoint" in capsys.readouterr().err
    argv[3] = "my_network:LinearPolicy"  # a class is no factory: it needs arguments
    assert evaluate([*argv, "--checkpoint", str(tmp_path / "linear.pt")]) == 2
    assert "--factory my_network:LinearPolicy" in capsys.readouterr().err


# ---- compact per-episode results: exported, read back, joined by a new method


def test_compact_results_give_the_same_estimates_and_join_a_new_method(
    eval_profile, eval_files, tmp_path, capsys, monkeypatch
):
    from windswarm.evaluation import results
    from windswarm.evaluation.commands import export_results
    from windswarm.evaluation.run import evaluate_controller

    files = [str(p) for p in eval_files.values()]
    folder = tmp_path / "compact"
    assert export_results(["--results", *files, "--out-dir", str(folder)]) == 0
    assert sorted(p.name for p in folder.iterdir()) == sorted(results.COMPACT_FILES)
    assert export_results(["--results", *files, "--out-dir", str(folder)]) == 2  # kept
    assert "--overwrite" in capsys.readouterr().err

    full, compact = results.load_results(files), results.load_compact(folder)
    assert list(compact) == list(full) and compact["full"].sizes["seed"] == 2
    times = EVALUATION["table_times"]
    for kwargs in ({"times": times}, {"episode_mean": True}):
        a, _ = results.summarize(full, "position_error", **kwargs)
        b, _ = results.summarize(compact, "position_error", **kwargs)
        for name in full:
            for field in ("point", "low", "high"):
                np.testing.assert_array_equal(getattr(a[name], field), getattr(b[name], field))

    # a new method joins the shipped rows without rerunning them
    from windswarm.swarm import DisturbanceObserver

    class Mine(DisturbanceObserver):
        name, label = "mine", "Mine"

    mine = results.from_dataset(evaluate_controller(Mine(0.5), eval_profile))
    joined = results.combine(compact, mine)
    for kwargs in ({"times": times}, {"episode_mean": True}):
        alone, _ = results.summarize(mine, "position_error", **kwargs)
        beside, _ = results.summarize(joined, "position_error", **kwargs)
        np.testing.assert_array_equal(alone["mine"].point, beside["mine"].point)
        assert np.all(alone["mine"].point[1:] > 0) if "times" in kwargs else True
    table = results.format_rows(joined)
    assert "| Mine | — |" in table and "| Ours - full model | 2 |" in table
    with pytest.raises(results.ResultsError, match="mine is in two result sets"):
        results.combine(compact, mine, mine)
    other = write_profile(tmp_path / "other.yaml", Path(eval_profile).parent, seed=6)
    other_cfg = {**yaml.safe_load(Path(other).read_text())}
    other_cfg["wind_dir"] = yaml.safe_load(Path(eval_profile).read_text())["wind_dir"]
    Path(other).write_text(yaml.safe_dump(other_cfg))
    moved = results.from_dataset(evaluate_controller(Mine(0.5), other))
    with pytest.raises(results.ResultsError, match="evaluated under another protocol"):
        results.combine(compact, moved)

    # the example script does the same from the command line
    monkeypatch.setattr(sys, "argv", [str(EXAMPLE), eval_profile, str(folder)])
    runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = capsys.readouterr().out
    assert "| Half observer (example) | — |" in out and "| Only trajectory tracking | — |" in out
