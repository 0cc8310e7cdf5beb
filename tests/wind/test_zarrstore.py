"""``windswarm export-zarr``: a split as one Zarr store, opened lazily by plain xarray."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from windswarm.cli import main as cli
from windswarm.wind import open_dataset
from windswarm.wind.dataset import WindFileError, split_ids

zarr = pytest.importorskip("zarr")


def test_export_zarr_opens_lazily_without_dask_and_matches_the_files(synthetic_dir, tmp_path):
    store = tmp_path / "test.zarr"
    assert cli(["export-zarr", str(synthetic_dir), "--split", "train", "--out", str(store)]) == 0
    assert (store / ".zmetadata").is_file()  # consolidated: one read opens it
    assert not list(tmp_path.glob(".test.zarr.tmp*"))
    train = split_ids(synthetic_dir, "train")
    with xr.open_zarr(store) as ds, open_dataset(synthetic_dir, split="train") as ref:
        # lazy: no variable is in memory after the open, and no dask array is made
        assert all(not v._in_memory for k, v in ds.data_vars.items()), "loaded at open"
        assert all(v.chunks is None for v in ds.data_vars.values())
        assert list(ds["field"].values) == train
        assert ds["u"].dims == ("field", "time", "y", "x")
        assert np.issubdtype(ds["time"].dtype, np.datetime64)  # CF time, as in the netCDF
        np.testing.assert_array_equal(ds["time_s"].values, ref["time_s"].values)
        for name in ("u", "v", "p", "vorticity", "reynolds_number"):
            assert ds[name].dtype == np.float32
            np.testing.assert_array_equal(ds[name].values, ref[name].values)  # bit for bit
            assert ds[name].attrs["units"] == ref[name].attrs["units"]
        np.testing.assert_array_equal(ds["seed"].values, ref["seed"].values)
        assert list(ds["split"].values) == ["train"] * len(train)
        frame = ds["u"].sel(field=train[-1]).isel(time=3).values
        np.testing.assert_array_equal(frame, ref["u"].sel(field=train[-1]).isel(time=3).values)
    with xr.open_dataset(store, engine="zarr") as ds:  # the other plain-xarray route
        assert ds.sizes["field"] == len(train)


def test_export_zarr_names_a_bad_folder_and_leaves_no_store(synthetic_dir, tmp_path, capsys):
    store = tmp_path / "none.zarr"
    assert cli(["export-zarr", str(tmp_path), "--out", str(store)]) == 1
    assert "index.csv" in capsys.readouterr().err
    assert not store.exists() and not list(tmp_path.glob(".none.zarr.tmp*"))
    from windswarm.wind.zarrstore import export_zarr

    with pytest.raises(WindFileError, match="no field with id"):
        export_zarr(synthetic_dir, store, ids=[99])
    assert not store.exists()
