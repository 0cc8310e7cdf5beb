"""Storage, CF compliance and integrity checks of the wind files."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from windswarm.cli import main as cli
from windswarm.wind import open_field
from windswarm.wind.dataset import (
    SUMS_NAME,
    WindFileError,
    field_path,
    file_sha256,
    read_index,
    split_ids,
)
from windswarm.wind.verify import verify_wind


@pytest.fixture
def wind_copy(small_wind_dir, tmp_path):
    """A private copy of the small dataset that a test may damage."""
    return shutil.copytree(small_wind_dir, tmp_path / "wind")


def test_files_are_self_describing(small_wind_dir):
    with open_field(0, data_dir=small_wind_dir) as ds:
        assert ds["u"].dims == ("time", "y", "x")
        assert ds["u"].attrs["standard_name"] == "x_wind"
        assert ds["v"].attrs["standard_name"] == "y_wind"
        assert ds["u"].attrs["units"] == "m s-1" and ds["p"].attrs["units"] == "Pa"
        assert ds["u"].dtype == np.float32
        assert ds["u"].encoding["chunksizes"] == (1, ds.sizes["y"], ds.sizes["x"])
        assert ds["u"].encoding["zlib"]
        assert ds.attrs["Conventions"].startswith("CF-1.12")
        assert ds.attrs["seed"] == int(read_index(small_wind_dir)[0]["seed"])
        assert "param_forcing_rate" in ds.attrs
        # no wall-clock time or absolute path leaks into the file (date_created is the
        # release's constant date, windswarm.wind.release.DATE_CREATED)
        text = json.dumps({k: str(v) for k, v in ds.attrs.items() if k != "date_created"})
        assert "/tmp" not in text and "2026" not in text


def test_split_is_recorded_by_id(small_wind_dir, small_wind_config):
    assert split_ids(small_wind_dir, "test") == small_wind_config.test_ids()
    train = split_ids(small_wind_dir, "train")
    assert sorted(train + small_wind_config.test_ids()) == list(range(3))


def test_sums_file_is_in_sha256sum_format(small_wind_dir):
    if shutil.which("sha256sum") is None:
        pytest.skip("sha256sum not installed")
    out = subprocess.run(["sha256sum", "-c", SUMS_NAME], cwd=small_wind_dir,
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr


def test_verify_passes_on_intact_files(small_wind_dir, capsys):
    assert verify_wind(small_wind_dir).all_problems() == []
    assert cli(["verify", str(small_wind_dir)]) == 0


def test_verify_names_a_file_with_a_flipped_byte(wind_copy, capsys):
    path = field_path(1, wind_copy)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    assert cli(["verify", str(wind_copy)]) == 1
    err = capsys.readouterr().err
    assert f"{path}: wrong checksum" in err
    assert "wind_000.nc" not in err


def test_verify_names_a_truncated_file(wind_copy, capsys):
    path = field_path(2, wind_copy)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    assert cli(["verify", str(wind_copy)]) == 1
    assert f"{path}: truncated" in capsys.readouterr().err
    with pytest.raises(WindFileError, match="wind_002.nc"):
        open_field(path).load()


def test_verify_names_a_missing_file(wind_copy, capsys):
    field_path(0, wind_copy).unlink()
    assert cli(["verify", str(wind_copy)]) == 1
    assert f"{field_path(0, wind_copy)}: missing" in capsys.readouterr().err


def test_verify_names_a_file_with_wrong_variables(wind_copy, capsys):
    path = field_path(0, wind_copy)
    with open_field(path) as ds:
        stripped = ds.load().drop_vars("p")
    stripped.to_netcdf(path)
    # make both manifests agree with the new bytes: only the variables are wrong now
    digest, size = file_sha256(path), path.stat().st_size
    index = (wind_copy / "index.csv").read_text().splitlines()
    row0 = index[1].split(",")
    header = index[0].split(",")
    row0[header.index("sha256")], row0[header.index("bytes")] = digest, str(size)
    index[1] = ",".join(row0)
    (wind_copy / "index.csv").write_text("\n".join(index) + "\n")
    sums = (wind_copy / SUMS_NAME).read_text().splitlines()
    sums[0] = f"{digest}  {path.name}"
    (wind_copy / SUMS_NAME).write_text("\n".join(sums) + "\n")
    assert cli(["verify", str(wind_copy)]) == 1
    assert f"{path}: wrong variables: missing p" in capsys.readouterr().err


def test_open_field_names_a_corrupt_file(tmp_path):
    bad = tmp_path / "wind_009.nc"
    bad.write_bytes(b"not a netcdf file at all")
    with pytest.raises(WindFileError, match="wind_009.nc: not a readable netCDF"):
        open_field(bad)
    with pytest.raises(WindFileError, match="wind_010.nc: wind file not found"):
        open_field(10, data_dir=tmp_path)


def test_plain_xarray_reads_the_files(small_wind_dir):
    ds = xr.open_dataset(field_path(0, small_wind_dir), decode_times=False)
    assert float(ds["time"][1] - ds["time"][0]) == pytest.approx(0.1)
    ds.close()


def test_cf_compliance_checker_reports_no_errors(small_wind_dir, tmp_path):
    report = tmp_path / "cf.json"
    cmd = [sys.executable, "-m", "compliance_checker.runner"]
    checker = shutil.which("cchecker.py")
    if checker:
        cmd = [checker]
    target = str(field_path(0, small_wind_dir))
    args = ["--test", "cf:1.11", "-f", "json", "-o", str(report), target]
    subprocess.run(cmd + args, check=False, timeout=300)
    result = json.loads(report.read_text())["cf:1.11"]
    errors = [p for p in result["high_priorities"] if p["value"][0] < p["value"][1]]
    assert result["high_count"] == 0, errors
    warnings = [m for p in result["medium_priorities"] for m in p["msgs"]]
    # the one accepted warning: the files declare CF-1.12, the checker knows CF-1.11
    assert all("CF-1.11" in m for m in warnings), warnings


def test_regenerated_files_are_checked_against_the_recorded_index(wind_copy, capsys):
    files = [str(field_path(i, wind_copy)) for i in range(3)]
    assert cli(["index-wind", *files, "--data-dir", str(wind_copy)]) == 0
    recorded = (wind_copy / "index.csv").read_text()
    # a field that no longer reproduces: the recorded manifests win and the field is named
    with open_field(field_path(1, wind_copy)) as ds:
        changed = ds.load()
    changed["u"][0, 0, 0] += 1.0
    changed.to_netcdf(field_path(1, wind_copy))
    assert cli(["index-wind", *files, "--data-dir", str(wind_copy)]) == 1
    err = capsys.readouterr().err
    assert "wind_001.nc: wrong checksum" in err and "wind_000.nc" not in err
    assert "no local record" in err and "flow: different" in err
    assert (wind_copy / "index.csv").read_text() == recorded
