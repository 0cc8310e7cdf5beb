"""Episode records, the rollout command and the scenario figure on real wind files."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import torch
import xarray as xr
import yaml
from swarm_banks import uniform_bank

from windswarm.plots import scenario
from windswarm.swarm.commands import rollout as rollout_command
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import Oracle, TrackingOnly
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rollout import rollout
from windswarm.swarm.winds import load_wind_split

QUIET = SwarmConfig(noise_position=0.0, noise_velocity=0.0, noise_pressure=0.0, episode_steps=30)


def test_record_has_dims_units_and_the_physics():
    env = SwarmEnv(QUIET, uniform_bank(4.0, 3.0), 2, seed=0)
    ds = rollout(env, TrackingOnly())
    assert dict(ds.sizes) == {"episode": 2, "robot": 25, "time": 30, "axis": 2}
    assert ds["position_error"].attrs["units"] == "m" and ds["drag"].attrs["units"] == "N"
    assert float(ds["position_error"].isel(time=0).max()) == 0.0  # starts on target
    assert float(ds["position_error"].isel(time=-1).min()) > 0.01  # pushed by the wind
    drag0 = ds["drag"].isel(time=0).values
    assert abs(drag0[..., 0] - 0.5 * 1.184 * 0.47 * torch.pi * 0.01 * 5 * 4).max() < 1e-6
    # Re = rho |w| L / mu of the uniform 5 m/s wind
    assert abs(float(ds["reynolds"].mean()) / (1.184 * 5 * 10 / 1.81e-5) - 1) < 1e-6
    total = ds["control_magnitude"]
    assert bool((abs(total - ds["tracking_magnitude"]) < 1e-6).all())  # no compensation

    oracle = rollout(SwarmEnv(QUIET, uniform_bank(4.0, 3.0), 2, seed=0), Oracle())
    assert float(oracle["position_error"].max()) < 1e-9
    xr.testing.assert_allclose(oracle["compensation"], -oracle["drag"])


def _profile(tmp_path, **swarm) -> str:
    path = tmp_path / "profile.yaml"
    path.write_text(yaml.safe_dump({"profile": "test", "seed": 3, "swarm": swarm}))
    return str(path)


def test_rollout_command_writes_a_record(small_wind_dir, tmp_path):
    winds = load_wind_split(small_wind_dir, "test")
    assert winds.t0 <= 0 and winds.t_end >= 4.0
    out = tmp_path / "observer.nc"
    argv = ["--config", _profile(tmp_path, episode_steps=60), "--data-dir", str(small_wind_dir)]
    argv += ["--controller", "observer", "--noise", "code", "--episodes", "2", "--out", str(out)]
    assert rollout_command(argv) == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["controller"] == "observer" and ds.attrs["seed"] == 3
        assert dict(ds.sizes) == {"episode": 2, "robot": 25, "time": 60, "axis": 2}
        assert list(ds["field_id"].values) == winds.ids * 2
        assert bool(ds["position_error"].notnull().all())


def test_scenario_figure(small_wind_dir, tmp_path):
    wind = next(small_wind_dir.glob("wind_*.nc"))
    out = tmp_path / "scenario.pdf"
    argv = [
        "--wind",
        str(wind),
        "--out",
        str(out),
        "--config",
        _profile(tmp_path, episode_steps=45),
    ]
    assert scenario.main(argv) == 0
    assert out.stat().st_size > 1000
    cfg = dataclasses.replace(QUIET, n=36)
    fig = scenario.draw(cfg, uniform_bank(2.0, 0.0), seed=0)
    assert len(fig.axes) == 4 and len(fig.axes[0].collections) == 3  # arrows, robots, target


def test_rollout_command_runs_a_controller_of_your_own(small_wind_dir, tmp_path, capsys):
    example = Path(__file__).resolve().parents[2] / "code" / "examples" / "custom_controller.py"
    out = tmp_path / "half.nc"
    argv = ["--config", _profile(tmp_path, episode_steps=30), "--data-dir", str(small_wind_dir)]
    argv += ["--episodes", "2", "--out", str(out)]
    assert rollout_command([*argv, "--controller", f"{example}:HalfObserver"]) == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["controller"] == "half_observer"
        assert float(abs(ds["compensation"]).max()) > 0  # it compensates
    assert rollout_command([*argv, "--controller", "pidd"]) == 2
    assert "swarm.controller = 'pidd': unknown" in capsys.readouterr().err


def test_package_rollout_is_the_function_whatever_was_imported_first():
    # the lazy package and its same-named submodule: the name must stay the function
    import subprocess
    import sys

    code = (
        "from windswarm.swarm.rollout import rollout as f\n"
        "from windswarm.swarm import rollout\n"
        "assert rollout is f and callable(rollout), rollout\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
