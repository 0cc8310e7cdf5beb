"""Physics and reproducibility of the generated fields (real fluidsim runs)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from windswarm.wind import open_field, spectral
from windswarm.wind.config import AIR_DENSITY
from windswarm.wind.dataset import content_hash, field_path, read_index, to_dataset
from windswarm.wind.generate import simulate_field


def _load(data_dir, field_id):
    with open_field(field_path(field_id, data_dir)) as ds:
        return ds.load()


def test_stored_velocity_is_divergence_free(small_wind_dir, small_wind_config):
    ds = _load(small_wind_dir, 0)
    u, v = ds["u"].values.astype(np.float64), ds["v"].values.astype(np.float64)
    length = small_wind_config.domain_length
    div = spectral.divergence(u, v, length)
    grad_scale = np.abs(spectral.gradient(u, length)[0]).max()
    assert grad_scale > 0.1  # a real, moving flow
    # float32 storage limits the cancellation to ~1e-7 of the gradients
    assert np.abs(div).max() < 1e-5 * grad_scale


def test_pressure_solves_the_poisson_equation(small_wind_dir, small_wind_config):
    ds = _load(small_wind_dir, 1)
    length = small_wind_config.domain_length
    u, v, p = (ds[name].values[::10].astype(np.float64) for name in ("u", "v", "p"))
    lhs = spectral.laplacian(p, length)
    rhs = AIR_DENSITY * spectral.pressure_source(u, v, length)
    rhs -= rhs.mean(axis=(-2, -1), keepdims=True)
    assert np.abs(rhs).max() > 0.1
    assert np.abs(lhs - rhs).max() < 1e-4 * np.abs(rhs).max()


def test_pressure_of_taylor_green_vortex_is_analytic():
    length, n = 10.0, 32
    x = np.arange(n) * length / n
    X, Y = np.meshgrid(x, x)
    k = 2 * np.pi / length
    u = np.sin(k * X) * np.cos(k * Y)
    v = -np.cos(k * X) * np.sin(k * Y)
    expected = AIR_DENSITY / 4 * (np.cos(2 * k * X) + np.cos(2 * k * Y))
    assert np.allclose(spectral.pressure_from_velocity(u, v, length, AIR_DENSITY), expected,
                       atol=1e-12)  # fmt: skip


def test_stored_vorticity_is_the_curl_of_the_velocity(small_wind_dir, small_wind_config):
    ds = _load(small_wind_dir, 2)
    u, v, w = (ds[name].values[-5:].astype(np.float64) for name in ("u", "v", "vorticity"))
    curl = spectral.vorticity(u, v, small_wind_config.domain_length)
    assert np.abs(curl - w).max() < 1e-4 * np.abs(w).max()


def test_frames_are_exactly_every_frame_period(small_wind_dir, small_wind_config):
    ds = _load(small_wind_dir, 0)
    time = ds["time"].values
    cfg = small_wind_config
    assert time[0] == 0.0
    assert len(time) == cfg.n_frames
    np.testing.assert_allclose(np.diff(time), cfg.frame_period, rtol=0, atol=1e-9)
    assert time[-1] >= cfg.window


def test_same_seed_gives_same_content_hash(small_wind_dir, small_wind_config):
    again = to_dataset(simulate_field(small_wind_config, 0), small_wind_config)
    index = {int(r["id"]): r for r in read_index(small_wind_dir)}
    assert content_hash(again) == index[0]["content_hash"]


def test_different_seeds_give_different_fields(small_wind_dir):
    rows = read_index(small_wind_dir)
    assert len({r["seed"] for r in rows}) == len(rows)
    assert len({r["content_hash"] for r in rows}) == len(rows)
    u0 = _load(small_wind_dir, 0)["u"].values
    u1 = _load(small_wind_dir, 1)["u"].values
    assert np.abs(u0 - u1).mean() > 0.1 * np.abs(u0).mean()


def test_max_speed_is_within_the_bound(small_wind_dir, small_wind_config):
    for row in read_index(small_wind_dir):
        ds = _load(small_wind_dir, int(row["id"]))
        speed = np.sqrt(ds["u"].values ** 2 + ds["v"].values ** 2)
        assert speed.max() <= small_wind_config.max_speed
        assert float(row["max_speed_m_s"]) == pytest.approx(speed.max(), abs=1e-3)


def test_a_field_above_the_bound_is_resimulated_under_similarity(small_wind_config):
    cfg = replace(small_wind_config, max_speed=2.0, window=2.0)
    result = simulate_field(cfg, 0)
    speed = np.sqrt(result.u**2 + result.v**2)
    assert result.attempts > 1 and result.scale < 1.0
    assert speed.max() <= cfg.max_speed
    # the effective parameters follow the similarity u -> c u, nu -> c nu, P -> c^3 P
    c = result.scale
    assert result.params["viscosity"] == pytest.approx(c * cfg.viscosity)
    assert result.params["forcing_rate"] == pytest.approx(c**3 * cfg.forcing_rate)


def test_reynolds_number_rises_over_the_window(small_wind_dir):
    slopes = []
    for row in read_index(small_wind_dir):
        re = _load(small_wind_dir, int(row["id"]))["reynolds_number"].values
        slopes.append(np.polyfit(np.arange(len(re)), re, 1)[0])
    assert np.mean(slopes) > 0


def test_reynolds_number_follows_its_definition(small_wind_dir):
    ds = _load(small_wind_dir, 1)
    speed = np.sqrt(ds["u"].values ** 2 + ds["v"].values ** 2)
    expected = 1.184 * speed.mean(axis=(1, 2)) * 10.0 / 1.81e-5
    np.testing.assert_allclose(ds["reynolds_number"].values, expected, rtol=1e-5)


def test_files_record_their_release_and_plain_seconds(small_wind_dir):
    from windswarm.wind import release

    path = field_path(0, small_wind_dir)
    # plain xarray, default decoding: time is datetime64 (CF), time_s is seconds
    with xr.open_dataset(path) as ds:
        assert np.issubdtype(ds["time"].dtype, np.datetime64)
        assert ds["time_s"].dtype == np.float64
        np.testing.assert_allclose(np.diff(ds["time_s"].values), 0.1, atol=1e-9)
        assert ds["time_s"].values[0] == 0.0
        u = ds["u"].swap_dims(time="time_s").sel(time_s=1.0)
        assert u.shape == (ds.sizes["y"], ds.sizes["x"])
        attrs = ds.attrs
    assert attrs["date_created"] == release.DATE_CREATED
    # a small custom field is labelled as not a release file (tests/wind/test_metadata.py)
    assert attrs["product_version"] == f"custom (not a file of release {release.DATASET_VERSION})"
    assert attrs["windswarm_version"] == release.WINDSWARM_VERSION
    assert attrs["windswarm_commit"] == release.WINDSWARM_COMMIT
    assert "wind_data/README.md" in attrs["data_card"]
    assert not any(key in ("param_source", "param_url") for key in attrs)


def test_file_bytes_do_not_depend_on_the_wall_clock(small_wind_dir, small_wind_config, tmp_path):
    # the same field written again later is the same file, byte for byte
    from windswarm.integrity import file_sha256
    from windswarm.wind.dataset import write_field

    again = write_field(simulate_field(small_wind_config, 0), small_wind_config, tmp_path / "a.nc")
    assert file_sha256(again) == file_sha256(field_path(0, small_wind_dir))
