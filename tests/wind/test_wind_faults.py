"""Wind faults met the way a user meets them: real files, real processes, real signals.

- files in other units or not the files of their index are refused by the simulator's
  loaders (``WindBank.from_files``, ``load_wind_split``: what training, evaluation and
  ``--data-dir`` use), naming file, variable and unit or size and sha256;
- a SIGTERM during ``generate-wind`` leaves neither its fluidsim folder nor a temporary
  file, and what a harder kill leaves is removed by the next run;
- ``generate-wind --like FILE`` regenerates a field bit for bit from its recorded
  parameters.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr
import yaml

from windswarm.integrity import file_sha256
from windswarm.swarm.winds import load_wind_split
from windswarm.wind.bank import WindBank
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import WindFileError, WindUnitsError, field_path, split_ids
from windswarm.wind.generate import WORKDIR_PREFIX

# a smoke-sized field that takes a few seconds (the conftest's small field, shorter)
QUICK = WindConfig(seed=7, n_fields=3, n_test=1, sim_grid=32, store_grid=32, spinup=1.0,
                   window=4.0, margin=0.5, steps_per_frame=8)  # fmt: skip
SLOW = dataclasses.replace(QUICK, sim_grid=128, window=60.0)  # runs long enough for a signal


def _profile(path: Path, cfg: WindConfig) -> Path:
    wind = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("seed", "source", "url")}
    config = {"profile": "faults", "seed": cfg.seed, "wind_dir": "wind_data",
              "results_dir": "results", "checkpoint_dir": "checkpoints", "wind": wind}  # fmt: skip
    path.write_text(yaml.safe_dump(config))
    return path


def _env(tmp: Path) -> dict[str, str]:
    tmp.mkdir(exist_ok=True)  # the run's temporary folders go here, where the test looks
    return {**os.environ, "OMP_NUM_THREADS": "1", "TMPDIR": str(tmp)}


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_the_simulators_loaders_refuse_other_units(synthetic_dir, tmp_path):
    data = shutil.copytree(synthetic_dir, tmp_path / "winds")
    path = field_path(split_ids(data, "train")[0], data)
    with xr.open_dataset(path, decode_times=False) as ds:
        ds = ds.load()
    attrs = dict(ds["u"].attrs, units="cm s-1")
    ds["u"] = ds["u"] * 100
    ds["u"].attrs = attrs
    path.unlink()
    ds.to_netcdf(path)
    message = rf"{path}: variable u has units 'cm s-1', not m s-1"
    with pytest.raises(WindUnitsError, match=message):
        WindBank.from_files([path])
    with pytest.raises(WindUnitsError, match=message):
        load_wind_split(data, "train")  # what training, evaluation and --data-dir load


def test_a_file_that_is_not_its_index_rows_is_refused_before_it_is_used(synthetic_dir, tmp_path):
    data = shutil.copytree(synthetic_dir, tmp_path / "winds")
    train = split_ids(data, "train")
    bank = load_wind_split(data, "train")
    assert [u["file"] for u in bank.used_files] == [str(field_path(i, data)) for i in train]
    assert {u["against"] for u in bank.used_files} == {"index.csv"}
    # another field's file copied over this one: same grid, valid netCDF, wrong bytes
    shutil.copy(field_path(train[1], data), field_path(train[0], data))
    size = field_path(train[1], data).stat().st_size
    with pytest.raises(WindFileError) as caught:
        load_wind_split(data, "train")
    message = str(caught.value)
    assert (
        f"{field_path(train[0], data)}: not the file {data / 'index.csv'} records ({size}"
        in message
    )
    assert f"windswarm verify {data} --ids {train[0]}" in message


def test_sigterm_during_generate_wind_leaves_no_folder_and_no_temporary_file(tmp_path):
    profile = _profile(tmp_path / "slow.yaml", SLOW)
    out = tmp_path / "wind" / "wind_000.nc"
    tmp = tmp_path / "tmp"
    cmd = [sys.executable, "-m", "windswarm", "generate-wind", "--config", str(profile),
           "--id", "0", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, env=_env(tmp), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 600
    while not list(tmp.glob(f"{WORKDIR_PREFIX}{proc.pid}-*")) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert list(tmp.glob(f"{WORKDIR_PREFIX}{proc.pid}-*")), "the fluidsim run never started"
    # inside the time loop on a fast machine, still importing on a slow one: either way the
    # exit is 143 (test_light_reader: a signal landing in an import)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=300) == 128 + signal.SIGTERM, proc.stderr.read()[-2000:]
    assert list(tmp.iterdir()) == []
    assert not out.exists() and not list(out.parent.glob(".*tmp*"))


def test_generate_wind_like_a_file_is_bit_identical_and_cleans_what_a_kill_left(tmp_path):
    profile = _profile(tmp_path / "quick.yaml", QUICK)
    first = tmp_path / "a" / "wind_001.nc"
    env = _env(tmp_path / "tmp")
    run = [sys.executable, "-m", "windswarm", "generate-wind"]
    out = subprocess.run([*run, "--config", profile, "--id", "1", "--out", first], env=env,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    # what a SIGKILL leaves: a fluidsim folder and a temporary file of a process now gone
    dead = _dead_pid()
    stale_dir = tmp_path / "tmp" / f"{WORKDIR_PREFIX}{dead}-abc"
    stale_dir.mkdir()
    (stale_dir / "state_phys.h5").write_bytes(b"x" * 100)
    again = tmp_path / "b" / "wind_001.nc"
    again.parent.mkdir()
    stale_file = again.with_name(f".{again.name}.tmp{dead}")
    stale_file.write_bytes(b"partial")
    out = subprocess.run([*run, "--like", first, "--out", again], env=env,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert file_sha256(again) == file_sha256(first)  # bit for bit, from the file alone
    assert not stale_dir.exists() and not stale_file.exists()
    assert list((tmp_path / "tmp").iterdir()) == []
    # --like with --config is refused, naming the conflict
    out = subprocess.run([*run, "--like", first, "--config", profile, "--out", again],
                         env=env, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert out.returncode == 2 and "--like takes the profile and id from the file" in out.stderr
