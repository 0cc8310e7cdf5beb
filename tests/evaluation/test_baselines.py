"""The baselines pipeline on real wind fields: validation tuning, test records, the table."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch
import xarray as xr

from windswarm.config import load_config
from windswarm.evaluation import baselines, protocol
from windswarm.evaluation.run import load_protocol_winds, settings
from windswarm.swarm.controllers import DisturbanceObserver
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.estimators import DecodedTracking
from windswarm.swarm.rollout import rollout

SMALL_GRIDS = {
    "residual": {"gain": [0.3, 0.9]},
    "decoded_tracking": {"gain": [0.5], "tracking_gain": [0.0, 2.0], "velocity_gain": [0.0]},
    "extrapolating": {"gain": [0.0, 1.0]},
    "lowpass_observer": {"cutoff_hz": [1.0, 4.0]},
    "fused_observer": {"weight": [0.0, 0.5], "length": [0.8]},
}


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_episode_scores_are_the_protocols_headline_and_the_envs_reward(eval_profile):
    config = load_config(eval_profile)
    cfg, profile_swarm = settings(config)
    swarm = protocol.protocol_swarm(profile_swarm.with_noise("mid"), cfg)
    winds = load_protocol_winds(config, cfg)
    score, reward, fields = baselines.episode_scores(DecodedTracking(0.5, 1.0), swarm, winds, cfg)

    ds = protocol.evaluate(DecodedTracking(0.5, 1.0), swarm, winds, cfg, "decoded_tracking")
    rows = [int(round(t / swarm.dt)) for t in cfg.table_times if t > 0]
    rows = [min(r, swarm.episode_steps - 1) for r in rows]  # 2 s is the last step, 29
    err = ds["position_error"].isel(method=0, seed=0).mean("robot").values  # (episode, time)
    np.testing.assert_allclose(score, err[:, rows].mean(axis=1), rtol=1e-5)
    np.testing.assert_array_equal(fields, ds["field_id"].values)

    # the reward the environment returns, step by step, in the protocol's first batch
    env = SwarmEnv(swarm, winds, cfg.batch_envs, protocol.episode_seed(cfg.seed))
    rec = rollout(env, DecodedTracking(0.5, 1.0), torch.arange(cfg.batch_envs) % 2)
    expected = rec["reward"].astype(np.float64).mean(("robot", "time")).values
    np.testing.assert_allclose(reward[: cfg.batch_envs], expected, rtol=1e-6)
    assert (reward < 0).all()


def test_refinement_adds_the_midpoints_one_constant_at_a_time():
    grid = {"a": [0.0, 1.0, 2.0], "b": [5.0, 7.0]}
    out = baselines._refinements(grid, {"a": 1.0, "b": 5.0})
    assert out == [{"a": 0.5, "b": 5.0}, {"a": 1.5, "b": 5.0}, {"a": 1.0, "b": 6.0}]


def test_tune_then_evaluate_then_table(eval_profile, tmp_path, monkeypatch):
    monkeypatch.setattr(baselines, "GRIDS", SMALL_GRIDS)
    tuned = tmp_path / "tuned"
    assert baselines.main(["tune", "--config", eval_profile, "--out-dir", str(tuned)]) == 0
    sweep, choices = _read(tuned / "sweep.csv"), _read(tuned / "choices.csv")
    assert {(c["noise"], c["row"]) for c in choices} == {
        (lv, r) for lv in baselines.NOISE_LEVELS for r in baselines.ROW_NAMES
    }
    for choice in (c for c in choices if c["objective"]):
        # the choice is the best of the validation runs of its method at its noise level
        runs = [
            s for s in sweep if (s["noise"], s["method"]) == (choice["noise"], choice["method"])
        ]
        col, best = (
            ("position_error_m", min) if choice["objective"] == "position" else ("mean_reward", max)
        )
        chosen = [s for s in runs if json.loads(s["params"]) == json.loads(choice["params"])]
        assert float(chosen[0][col]) == best(float(s[col]) for s in runs), choice["row"]
        assert len(runs) > 1
    # the low-pass grid [1, 4] is refined with the midpoint 2.5 next to the best value
    lowpass = {
        json.loads(s["params"])["cutoff_hz"] for s in sweep if s["method"] == "lowpass_observer"
    }
    assert lowpass == {1.0, 2.5, 4.0}
    # tracking only is the ratio's reference
    assert all(float(s["ratio"]) == 1 for s in sweep if s["method"] == "tracking")

    records = []
    for level in ("paper", "as_run"):
        argv = ["evaluate", "--config", eval_profile, "--choices", str(tuned / "choices.csv")]
        argv += ["--noise", level, "--out-dir", str(tmp_path / "eval" / level)]
        assert baselines.main(argv) == 0
        records += sorted((tmp_path / "eval" / level).glob("*.nc"))
    assert len(records) == 2 * len(baselines.ROWS)
    with xr.open_dataset(tmp_path / "eval" / "as_run" / "residual.nc") as ds:
        assert ds.attrs["name"] == "residual" and ds.attrs["split"] == "test"
        assert json.loads(ds.attrs["swarm_config"])["noise_position"] == 0.1
        chosen = [c for c in choices if (c["noise"], c["row"]) == ("as_run", "residual")]
        assert json.loads(ds.attrs["constants"]) == json.loads(chosen[0]["params"])
        assert ds["episode_reward"].dims == ("episode",)
        # the metered rewards of the record are the environment's (episode_scores' pass)
        config = load_config(eval_profile)
        cfg, profile_swarm = settings(config)
        swarm = protocol.protocol_swarm(profile_swarm.with_noise("code"), cfg)
        residual = baselines.make("residual", json.loads(chosen[0]["params"]))
        score, reward, _ = baselines.episode_scores(
            residual, swarm, load_protocol_winds(config, cfg), cfg
        )
        np.testing.assert_allclose(ds["episode_reward"].values, reward, rtol=1e-12)

    out = tmp_path / "figures"
    argv = ["table", "--results", *map(str, records), "--choices", str(tuned / "choices.csv")]
    argv += ["--out-dir", str(out), "--episodes", str(tmp_path / "episodes.csv")]
    assert baselines.main(argv) == 0
    table = _read(out / "baselines_table.csv")
    assert [r["row"] for r in table] == list(baselines.ROW_NAMES) * 2
    for r in table:
        assert float(r["error_low"]) <= float(r["error_m"]) <= float(r["error_high"])
        if r["row"] == "tracking":
            assert float(r["ratio"]) == 1
    oracle = {r["noise"]: float(r["error_m"]) for r in table if r["row"] == "oracle"}
    tracking = {r["noise"]: float(r["error_m"]) for r in table if r["row"] == "tracking"}
    assert all(oracle[lv] < tracking[lv] for lv in oracle)
    assert "Decoded tracking, reward-tuned" in (out / "baselines_table.md").read_text()
    episodes = _read(tmp_path / "episodes.csv")
    assert len(episodes) == 2 * len(baselines.ROWS) * 4  # 4 test episodes per record

    # the paper-noise estimators join the ablation table beside `windswarm evaluate`'s rows
    from windswarm.evaluation import table as ablation
    from windswarm.evaluation.commands import evaluate

    shipped = []
    for method in ("tracking", "observer"):
        shipped.append(tmp_path / f"{method}.nc")
        assert (
            evaluate(["--config", eval_profile, "--method", method, "--out", str(shipped[-1])]) == 0
        )
    estimators = [tmp_path / "eval" / "paper" / f"{r}.nc" for r in baselines.ROW_NAMES[3:]]
    argv = ["--results", *map(str, shipped + estimators), "--out-dir", str(tmp_path / "abl")]
    assert ablation.main(argv) == 0
    rows = _read(tmp_path / "abl" / "ablation_table.csv")
    blocks = {r["method"]: r["block"] for r in rows}
    assert all(blocks[r] == "estimators" for r in baselines.ROW_NAMES[3:])
    labels = {r["method"]: r["label"] for r in rows}
    assert labels["decoded_tracking_reward"].startswith("Decoded tracking, reward-tuned (gain ")
    assert labels["observer"] == "Disturbance observer"


def test_a_bad_choices_file_is_named(tmp_path):
    path = tmp_path / "choices.csv"
    header = ",".join(baselines.CHOICE_HEADER)
    path.write_text(header + "\npaper,pid,pid,position,{},0.1,-1\n")
    with pytest.raises(ValueError, match=r"choices.csv, line 2: unknown noise 'paper' or row"):
        baselines.read_choices(path)
    path.write_text("noise,row\n")
    with pytest.raises(ValueError, match=r"choices.csv: missing column"):
        baselines.read_choices(path)


def test_observer_row_is_the_plain_observer():
    assert isinstance(baselines.make("observer", {}), DisturbanceObserver)
    assert type(baselines.make("observer", {})).__name__ == "DisturbanceObserver"


def test_the_workflow_lists_the_rows_and_levels_of_the_module():
    from windswarm.config import PROJECT_ROOT
    from windswarm.evaluation.table import ESTIMATORS

    lines = (PROJECT_ROOT / "rules" / "common.smk").read_text().splitlines()
    statements, depth = [], 0  # each assignment to the two lists, with its continuation lines
    for line in lines:
        if depth or line.startswith(("BASELINE_ROWS", "BASELINE_LEVELS")):
            statements.append(line)
            depth += line.count("[") + line.count("(") - line.count("]") - line.count(")")
    names: dict = {}
    exec("\n".join(statements), names)
    assert names["BASELINE_ROWS"] == list(baselines.ROW_NAMES)
    assert names["BASELINE_LEVELS"] == list(baselines.NOISE_LEVELS)
    assert ESTIMATORS == baselines.ROW_NAMES[3:]  # the ablation table's estimator block


def test_the_figures_render_from_the_committed_results(tmp_path):
    from windswarm.config import PROJECT_ROOT
    from windswarm.plots import noise_sweep, residual_ratio

    runs = PROJECT_ROOT / "runs" / "default"
    table = runs / "figures" / "baselines_table.csv"
    argv = ["--table", str(table), "--out", str(tmp_path / "noise_sweep.pdf")]
    assert noise_sweep.main(argv) == 0
    sweep = runs / "results" / "baselines" / "sweep.csv"
    assert residual_ratio.main(["--sweep", str(sweep), "--out", str(tmp_path / "r.pdf")]) == 0
    for name in ("noise_sweep.pdf", "noise_sweep.png", "r.pdf", "r.png"):
        assert (tmp_path / name).stat().st_size > 5000, name
    # the committed table holds every row at every level
    rows = _read(table)
    assert {(r["noise"], r["row"]) for r in rows} == {
        (lv, r) for lv in baselines.NOISE_LEVELS for r in baselines.ROW_NAMES
    }
