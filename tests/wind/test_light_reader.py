"""The light reader: reading, splits, NumPy sampling, verify and fetch without the simulator.

These tests need numpy, xarray, netCDF4, requests and pytest only: CI runs them in a venv
that has no torch, numba or fluidsim (``.ci/run``), so a top-level import of those in the
reader fails the build. Their fields are synthetic files (``conftest.py``), served by a
real HTTP server on 127.0.0.1; faults are real files, real pages, real signals.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from windswarm.cli import main as cli
from windswarm.integrity import file_sha256
from windswarm.wind import WindField, interp_periodic, open_dataset, open_field, split_ids
from windswarm.wind.dataset import WindFileError, WindUnitsError, field_path, read_index
from windswarm.wind.fetch import FetchError, fetch, part_path, terminate_as_exit
from windswarm.wind.verify import verify_wind

REPO = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "numba", "fluidsim", "scipy", "matplotlib")


def _rewrite(path: Path, change) -> None:
    """Rewrite a wind file in place after ``change(ds)`` (a real netCDF file, read back)."""
    with xr.open_dataset(path, decode_times=False) as ds:
        ds = ds.load()
    ds = change(ds)
    path.unlink()
    ds.to_netcdf(path, engine="netcdf4")


def test_the_reader_imports_neither_torch_nor_numba_nor_fluidsim(synthetic_dir):
    code = f"""
import sys
import windswarm.wind as w
from windswarm.cli import main
ds = w.open_dataset({str(synthetic_dir)!r}, split="train")
float(ds["u"].isel(field=0, time=3, y=2, x=1))
ids = w.split_ids({str(synthetic_dir)!r}, "test")
f = w.WindField.open(ids[0], data_dir={str(synthetic_dir)!r})
f.sample(0.55, 3.3, 9.9)
assert w.verify_wind({str(synthetic_dir)!r}).ok
assert main(["verify", {str(synthetic_dir)!r}]) == 0
import windswarm.wind.fetch
print(sorted(m for m in {HEAVY!r} if m in sys.modules))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_fetch_into_an_empty_folder_then_verify_present_and_open_a_split(
    mirror, synthetic_dir, tmp_path, monkeypatch, capsys
):
    url, state = mirror
    dest = tmp_path / "anywhere" / "winds"
    root = file_sha256(synthetic_dir / "SHA256SUMS")  # the registry's root hash
    args = ["fetch", "--url", url, "--dest", str(dest), "--split", "test", "--sums-sha256", root]
    handler = signal.getsignal(signal.SIGTERM)
    assert cli(args) == 0
    assert signal.getsignal(signal.SIGTERM) is handler  # the command restores the handler
    test_ids = split_ids(synthetic_dir, "test")
    expected = {"SHA256SUMS", "index.csv", "fingerprints.nc4"}
    expected |= {field_path(i, ".").name for i in test_ids}
    assert {p.name for p in dest.iterdir()} == expected  # self-contained, nothing else
    assert not any(name.startswith("wind_") and name.endswith(".nc") and int(name[5:8]) not in
                   test_ids for name in state.requests)  # fmt: skip
    capsys.readouterr()
    assert cli(["verify", str(dest), "--present"]) == 0
    assert f"verify: {dest} OK" in capsys.readouterr().out
    assert not verify_wind(dest).ok  # without --present the absent train files are missing
    monkeypatch.chdir(tmp_path)  # open_dataset works from any working directory
    with open_dataset(dest, split="test") as ds:
        assert list(ds["field"].values) == test_ids
        with open_field(field_path(test_ids[0], synthetic_dir)) as ref:
            np.testing.assert_array_equal(ds["u"].isel(field=0).values, ref["u"].values)
    # --ids adds fields; what is there already is not downloaded again
    before = len(state.requests)
    fetch(url, dest, ids=[0, *test_ids])
    assert state.requests[before:] == ["wind_000.nc"]
    assert verify_wind(dest, present=True).ok


def test_a_mirror_whose_manifest_is_not_the_releases_is_refused(mirror, tmp_path):
    url, _ = mirror
    dest = tmp_path / "winds"
    # the default root hash is the release's, which the synthetic mirror is not
    with pytest.raises(FetchError, match=r"SHA256SUMS: refused, sha256 of the \d+ bytes"):
        fetch(url, dest)
    assert list(dest.iterdir()) == []


def test_an_html_page_served_in_place_of_a_file_is_refused(mirror, synthetic_dir, tmp_path):
    url, state = mirror
    state.html = True
    dest = tmp_path / "winds"
    root = file_sha256(synthetic_dir / "SHA256SUMS")
    with pytest.raises(FetchError) as caught:
        fetch(url, dest, ids=[1], sums_sha256=root)
    message = str(caught.value)
    size = len(state.PAGE)
    assert (
        f"{dest / 'wind_001.nc'}: refused, {url}/wind_001.nc answered with {size} bytes" in message
    )
    assert "of HTML (Content-Type text/html" in message and "nothing was kept" in message
    assert not (dest / "wind_001.nc").exists() and not part_path(dest / "wind_001.nc").exists()
    assert {p.name for p in dest.iterdir()} == {"SHA256SUMS", "index.csv", "fingerprints.nc4"}


def test_sigterm_during_fetch_leaves_only_a_git_ignored_part_that_the_next_run_resumes(
    mirror, synthetic_dir, tmp_path
):
    url, state = mirror
    state.bytes_per_s = 20_000  # the largest file takes seconds: time to send the signal
    dest = tmp_path / "winds"
    root = file_sha256(synthetic_dir / "SHA256SUMS")
    name = max(state.files, key=lambda n: len(state.files[n]) if n.endswith(".nc") else 0)
    cmd = [sys.executable, "-m", "windswarm", "fetch", "--url", url, "--dest", str(dest),
           "--ids", str(int(name[5:8])), "--sums-sha256", root]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    part = part_path(dest / name)
    deadline = time.monotonic() + 300
    while not (part.is_file() and part.stat().st_size > 4096) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert part.is_file(), "the transfer never started"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=300) == 128 + signal.SIGTERM
    left = sorted(p.name for p in dest.iterdir() if p.name not in
                  ("SHA256SUMS", "index.csv", "fingerprints.nc4"))  # fmt: skip
    assert left == [part.name]  # no tmpXXXXXXXX, no half file under the final name
    ignored = subprocess.run(["git", "check-ignore", "--no-index", f"wind_data/{part.name}"],
                             cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert ignored.returncode == 0, "the part file would dirty a clone's wind_data/"
    kept = part.stat().st_size
    state.bytes_per_s = None
    transfer_log = fetch(url, dest, ids=[int(name[5:8])])
    assert file_sha256(transfer_log[0]) == file_sha256(synthetic_dir / name)
    assert not part.exists() and kept > 0


def test_units_other_than_the_datasets_are_refused_naming_file_variable_and_unit(
    synthetic_dir, tmp_path, capsys
):
    data = shutil.copytree(synthetic_dir, tmp_path / "winds")
    path = field_path(1, data)

    def centimetres(ds):
        attrs = dict(ds["u"].attrs, units="cm s-1")
        ds["u"] = ds["u"] * 100
        ds["u"].attrs = attrs
        return ds

    _rewrite(path, centimetres)
    message = rf"{path}: variable u has units 'cm s-1', not m s-1"
    with pytest.raises(WindUnitsError, match=message):
        open_field(path)
    with pytest.raises(WindUnitsError, match=message):
        WindField.open(path)
    with pytest.raises(WindUnitsError, match=message):
        open_dataset(data, split="train")
    assert cli(["verify", str(data), "--ids", "1"]) == 1
    err = capsys.readouterr().err
    assert "variable u has units 'cm s-1', not m s-1" in err and "flow:" not in err
    # an equivalent spelling is the same unit
    _rewrite(path, lambda ds: (ds["u"].attrs.update(units="m/s"), ds)[1])
    with open_field(path) as ds:
        assert ds["u"].attrs["units"] == "m/s"
    _rewrite(path, lambda ds: (ds["p"].attrs.update(units="hPa"), ds)[1])
    with pytest.raises(WindUnitsError, match=rf"{path}: variable p has units 'hPa', not Pa"):
        open_field(path)


def test_verify_names_frames_at_another_period_not_an_infinite_deviation(
    synthetic_dir, tmp_path, capsys
):
    data = shutil.copytree(synthetic_dir, tmp_path / "winds")
    path = field_path(2, data)
    _rewrite(path, lambda ds: ds.isel(time=slice(None, None, 2)))
    assert cli(["verify", str(data), "--ids", "2"]) == 1
    err = capsys.readouterr().err
    assert f"{path}: 13 frames every 0.2 s, index.csv says 26 every 0.1 s" in err
    assert "inf" not in err


@pytest.mark.parametrize("kind", ["file", "missing"])
def test_verify_and_the_index_name_a_file_or_missing_folder(synthetic_dir, tmp_path, kind, capsys):
    target = field_path(0, synthetic_dir) if kind == "file" else tmp_path / "nowhere"
    assert cli(["verify", str(target)]) == 1
    err = capsys.readouterr().err
    said = "a file, not a wind folder" if kind == "file" else "no such folder"
    assert f"{target}: {said}" in err and "index-wind" not in err
    with pytest.raises(WindFileError, match=said):
        read_index(target)  # what load_wind_split and --data-dir read first


def test_verify_present_checks_only_the_files_there(synthetic_dir, tmp_path, capsys):
    data = shutil.copytree(synthetic_dir, tmp_path / "winds")
    field_path(0, data).unlink()
    field_path(2, data).unlink()
    report = verify_wind(data, present=True)
    assert report.ok and [c.field_id for c in report.fields] == [1, 3]
    assert cli(["verify", str(data)]) == 1
    assert capsys.readouterr().err.count(": missing") == 2
    # a present file that is altered is still caught
    with open(field_path(3, data), "r+b") as f:
        f.seek(-1000, os.SEEK_END)
        byte = f.read(1)
        f.seek(-1000, os.SEEK_END)
        f.write(bytes([byte[0] ^ 0xFF]))
    assert not verify_wind(data, present=True).ok


def test_interp_periodic_is_the_sampler_on_plain_xarray_and_wraps_around(synthetic_dir):
    path = field_path(0, synthetic_dir)
    field = WindField.open(path)
    rng = np.random.default_rng(0)
    t = rng.uniform(0, field.t_end, 200)
    x, y = rng.uniform(-15, 25, (2, 200))  # outside the 10 m domain: wrapped
    expected = field.sample(t, x, y)
    with xr.open_dataset(path) as plain:  # datetime64 time: time_s is used
        assert np.issubdtype(plain["time"].dtype, np.datetime64)
        got = interp_periodic(plain, t, x, y)
    for name, values in zip(("u", "v", "p"), expected, strict=True):
        np.testing.assert_array_equal(got[name], values)  # the same bits
    # periodic: x and x + L give the same value (to the rounding of x / dx); at a node the
    # stored value
    lx = field.lx
    a = interp_periodic(open_field(path), 0.3, [1.0, 1.0 + lx], [2.0, 2.0 - lx])["u"]
    assert a[0] == pytest.approx(a[1], rel=1e-12)
    with open_field(path) as ds:
        node = interp_periodic(ds, ds["time"].values[4], ds["x"].values[5], ds["y"].values[7])
        assert node["u"] == pytest.approx(float(ds["u"][4, 7, 5]), rel=1e-6)
        vort = interp_periodic(ds, 0.25, 3.0, 4.0, variables=("vorticity",))
        assert set(vort) == {"vorticity"}


def test_a_trusted_manifest_is_copied_in_but_never_written_over_a_reference(
    mirror, synthetic_dir, tmp_path
):
    url, _ = mirror
    dest = tmp_path / "winds"
    fetch(url, dest, ids=[2], manifest=synthetic_dir / "SHA256SUMS")
    assert (dest / "SHA256SUMS").read_bytes() == (synthetic_dir / "SHA256SUMS").read_bytes()
    assert verify_wind(dest, present=True).ok
    other = tmp_path / "other.sums"
    other.write_text((synthetic_dir / "SHA256SUMS").read_text().replace("index.csv", "x.csv"))
    before = (dest / "SHA256SUMS").read_bytes()
    with pytest.raises(FetchError, match="differs from --manifest .*nothing was changed"):
        fetch(url, dest, ids=[2], manifest=other)
    assert (dest / "SHA256SUMS").read_bytes() == before


class _SignalsWhileNamed:
    """A descriptor whose ``__set_name__`` (run while a class body is made, as in an import)
    receives a real SIGTERM: Python 3.11 wraps what the handler raises in a RuntimeError."""

    def __set_name__(self, owner, name):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler runs before this returns


def test_sigterm_landing_in_an_import_still_exits_143_and_restores_the_handler():
    handler = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as caught, terminate_as_exit():

        class Named:  # noqa: F841  (made for its __set_name__)
            attribute = _SignalsWhileNamed()

    assert caught.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is handler
    with pytest.raises(RuntimeError, match="not a signal"), terminate_as_exit():
        raise RuntimeError("not a signal")  # an error without a signal stays itself
