"""The dataset as one lazy xarray.Dataset with a field dimension, and its statistics."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import xarray as xr

from windswarm.wind.catalog import open_dataset, read_statistics, statistics, write_statistics
from windswarm.wind.dataset import WindFileError, field_path, open_field, read_index


def test_the_whole_dataset_opens_lazily_with_a_field_dimension(small_wind_dir, small_wind_config):
    with open_dataset(small_wind_dir) as ds:
        n = small_wind_config.store_grid
        assert dict(ds["u"].sizes) == {
            "field": 3,
            "time": small_wind_config.n_frames,
            "y": n,
            "x": n,
        }
        assert ds["reynolds_number"].dims == ("field", "time")
        assert list(ds["field"].values) == [0, 1, 2]
        index = {int(r["id"]): r for r in read_index(small_wind_dir)}
        assert list(ds["split"].values) == [index[i]["split"] for i in range(3)]
        assert list(ds["seed"].values) == [int(index[i]["seed"]) for i in range(3)]
        # nothing is read until asked for
        assert not isinstance(ds["u"].variable._data, np.ndarray)
        assert ds["time"].values[1] == pytest.approx(0.1)  # seconds
        with open_field(field_path(2, small_wind_dir)) as one:
            expected = one["v"].isel(time=17).values
            np.testing.assert_array_equal(ds["v"].sel(field=2).isel(time=17).values, expected)
            np.testing.assert_array_equal(
                ds["v"].isel(field=[2, 0], time=slice(15, 20)).values[0, 2], expected
            )
            assert ds["u"].attrs["units"] == one["u"].attrs["units"] == "m s-1"


def test_one_split_opens_only_its_fields(small_wind_dir):
    test_ids = [int(r["id"]) for r in read_index(small_wind_dir) if r["split"] == "test"]
    with open_dataset(small_wind_dir, split="test") as ds:
        assert list(ds["field"].values) == test_ids
        assert set(ds["split"].values) == {"test"}
        mean = float(ds["u"].isel(time=0).mean())
    with open_field(field_path(test_ids[0], small_wind_dir)) as one:
        assert mean == pytest.approx(float(one["u"].isel(time=0).mean()), rel=1e-6, abs=1e-9)


def test_unknown_ids_splits_and_mismatched_files_are_named(small_wind_dir, tmp_path):
    with pytest.raises(WindFileError, match=r"index.csv: no field with id\(s\) \[9\]"):
        open_dataset(small_wind_dir, ids=[0, 9])
    with pytest.raises(WindFileError, match="no field in split 'val'"):
        open_dataset(small_wind_dir, split="val")
    data = shutil.copytree(small_wind_dir, tmp_path / "wind")
    with open_field(field_path(1, data)) as ds:
        short = ds.load().isel(time=slice(0, 40))
    short.to_netcdf(field_path(1, data))
    with pytest.raises(
        WindFileError, match=r"wind_001.nc: coordinate time differs from .*wind_000"
    ):
        open_dataset(data)


def test_statistics_match_numpy_per_field_and_pooled(small_wind_dir, tmp_path):
    rows = statistics(small_wind_dir)
    by_field = {str(r["field"]): r for r in rows}
    assert set(by_field) == {"0", "1", "2", "train", "test", "all"}
    values = {}
    for i in range(3):
        with open_field(field_path(i, small_wind_dir)) as ds:
            values[i] = {k: ds[k].values.astype(np.float64) for k in ("u", "v", "p", "vorticity")}
        values[i]["speed"] = np.hypot(values[i]["u"], values[i]["v"])
        row = by_field[str(i)]
        for name in ("u", "p", "vorticity"):
            assert row[f"{name}_mean"] == pytest.approx(values[i][name].mean(), rel=1e-9, abs=1e-12)
            assert row[f"{name}_std"] == pytest.approx(values[i][name].std(), rel=1e-6)
        assert row["speed_max"] == pytest.approx(values[i]["speed"].max(), rel=1e-12)
    train = [i for i in range(3) if by_field[str(i)]["split"] == "train"]
    pooled_v = np.concatenate([values[i]["v"].ravel() for i in train])
    assert by_field["train"]["v_mean"] == pytest.approx(pooled_v.mean(), rel=1e-9, abs=1e-12)
    assert by_field["train"]["v_std"] == pytest.approx(pooled_v.std(), rel=1e-6)
    all_speed = max(values[i]["speed"].max() for i in range(3))
    assert by_field["all"]["speed_max"] == pytest.approx(all_speed, rel=1e-12)
    path = write_statistics(rows, tmp_path / "statistics.csv")
    table = read_statistics(path)
    assert float(table["all"]["u_std"]) == pytest.approx(by_field["all"]["u_std"], rel=1e-5)


def test_plain_xarray_concat_matches_the_catalog(small_wind_dir):
    # what a user without windswarm does, eagerly; the catalog gives the same numbers lazily
    paths = [field_path(i, small_wind_dir) for i in range(3)]
    eager = xr.concat([xr.open_dataset(p, decode_times=False)["p"] for p in paths], dim="field")
    with open_dataset(small_wind_dir) as ds:
        np.testing.assert_array_equal(ds["p"].isel(time=-1).values, eager.isel(time=-1).values)


def test_the_committed_statistics_belong_to_the_committed_index():
    # a new release must come with new statistics: the per-field maxima are the index's
    from windswarm.config import PROJECT_ROOT

    data = PROJECT_ROOT / "wind_data"
    table = read_statistics(data / "statistics.csv")
    index = read_index(data)
    assert {str(int(r["id"])) for r in index} | {"train", "test", "all"} == set(table)
    for row in index:
        stats = table[str(int(row["id"]))]
        assert stats["split"] == row["split"]
        assert float(stats["speed_max"]) == pytest.approx(float(row["max_speed_m_s"]), abs=1e-4)
    test_ids = [r for r in index if r["split"] == "test"]
    assert float(table["test"]["speed_max"]) == pytest.approx(
        max(float(r["max_speed_m_s"]) for r in test_ids), abs=1e-4
    )
