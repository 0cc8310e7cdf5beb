"""Other hardware, emulated in CI: a field regenerated with another FFTW planning passes.

FFTW planned with ``FFTW_UNALIGNED`` takes no SIMD codelets, so it rounds like a CPU with
other vector units (``WINDSWARM_FFTW_EXTRA_FLAGS``). A small field (64 x 64, 16.5 s) is
regenerated that way by ``windswarm generate-wind``, which writes its local record. Then
``windswarm verify`` and the wind stage's ``verify_wind_field`` rule (a real Snakemake run)
must accept it. A truly different field (another seed, a changed forcing) must be refused.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import yaml

from windswarm.config import PROJECT_ROOT
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import content_hash, field_path, open_field
from windswarm.wind.generate import FFTW_FLAGS_ENV
from windswarm.wind.verify import verify_wind

# the conftest's small field at 64^2, run 16.5 s: long enough that FFTW round-off reaches
# the float32 files here (at 32^2 and 9.5 s it does not), cheap enough for CI
HW_WIND = WindConfig(seed=7, n_fields=2, n_test=1, sim_grid=64, store_grid=64, spinup=6.0,
                     window=10.0, margin=0.5, steps_per_frame=10)  # fmt: skip


def _profile(path, **wind_changes):
    wind = {k: v for k, v in dataclasses.asdict(replace(HW_WIND, **wind_changes)).items()
            if k not in ("seed", "source", "url")}  # fmt: skip
    config = {"profile": "hw", "seed": HW_WIND.seed, "wind_dir": "wind_data",
              "results_dir": "results", "checkpoint_dir": "checkpoints", "wind": wind}  # fmt: skip
    path.write_text(yaml.safe_dump(config))
    return path


def _windswarm(*args, env=None):
    out = subprocess.run([sys.executable, "-m", "windswarm", *map(str, args)],
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "OMP_NUM_THREADS": "1", **(env or {})})  # fmt: skip
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A workdir with two canonical fields, their index, fingerprints and SHA256SUMS."""
    work = tmp_path_factory.mktemp("hardware")
    profile = _profile(work / "hw.yaml")
    data = work / "wind_data"
    for field_id in (0, 1):
        out = _windswarm("generate-wind", "--config", profile, "--id", field_id,
                         "--out", field_path(field_id, data))  # fmt: skip
        assert out.returncode == 0, out.stderr[-2000:]
    files = [field_path(i, data) for i in (0, 1)]
    out = _windswarm("index-wind", *files, "--data-dir", data)
    assert out.returncode == 0, out.stderr[-2000:]
    return work


@pytest.fixture
def workdir(reference, tmp_path):
    return shutil.copytree(reference, tmp_path / "work")


def _regenerate(workdir, env=None, **wind_changes):
    profile = _profile(workdir / "changed.yaml", **wind_changes)
    path = field_path(0, workdir / "wind_data")
    out = _windswarm("generate-wind", "--config", profile, "--id", 0, "--out", path, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    return path


def _wind_stage(workdir):
    """The wind stage's single-field check, as later stages run it (real Snakemake)."""
    snakemake = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    cmd = [*snakemake.split(), "--snakefile", str(PROJECT_ROOT / "Snakefile"), "--cores", "1",
           "--directory", str(workdir), f"--configfile={workdir / 'hw.yaml'}",
           "results/verified/wind_000.ok"]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def test_the_emulation_changes_the_fft_rounding():
    import pyfftw

    x = np.random.default_rng(0).standard_normal((64, 64))
    spectra = []
    for flags in (("FFTW_ESTIMATE",), ("FFTW_ESTIMATE", "FFTW_UNALIGNED")):
        a = pyfftw.empty_aligned((64, 64), np.float64)
        k = pyfftw.empty_aligned((64, 33), np.complex128)
        plan = pyfftw.FFTW(a, k, axes=(0, 1), flags=flags, threads=1)
        a[:] = x
        plan()
        spectra.append(k.copy())
    if np.array_equal(*spectra):
        pytest.skip("this FFTW rounds the same without SIMD codelets: nothing to emulate")
    assert np.abs(spectra[0] - spectra[1]).max() < 1e-12 * np.abs(spectra[0]).max()


def test_other_fftw_planning_is_accepted_as_equivalent(workdir):
    canonical = field_path(0, workdir / "wind_data")
    with open_field(canonical) as ds:
        before = content_hash(ds)
    path = _regenerate(workdir, env={FFTW_FLAGS_ENV: "FFTW_UNALIGNED"})
    with open_field(path) as ds:
        changed = content_hash(ds) != before
    check = verify_wind(workdir / "wind_data", ids=[0]).fields[0]
    if not changed:
        pytest.skip("the emulated run rounded to the same float32 files here")
    assert check.level == "equivalent", check.problems
    assert check.comparison.max_deviation < check.comparison.tolerance
    assert "FFTW_UNALIGNED" in check.detail
    out = _windswarm("verify", workdir / "wind_data")
    assert out.returncode == 0, out.stderr
    assert "equivalent" in out.stdout and "1 bit-identical, 1 equivalent" in out.stdout
    stage = _wind_stage(workdir)
    assert stage.returncode == 0, stage.stdout[-2000:] + stage.stderr[-2000:]
    assert "equivalent" in (workdir / "results" / "verified" / "wind_000.ok").read_text()
    log = (workdir / "results" / "logs" / "verify_wind" / "000.log").read_text()
    assert log.count("equivalent within the tolerance") == 1


def test_another_seed_is_refused(workdir):
    profile = _profile(workdir / "other.yaml")
    text = profile.read_text().replace(f"seed: {HW_WIND.seed}", f"seed: {HW_WIND.seed + 1}")
    profile.write_text(text)
    path = field_path(0, workdir / "wind_data")
    out = _windswarm("generate-wind", "--config", profile, "--id", 0, "--out", path)
    assert out.returncode == 0, out.stderr[-2000:]
    check = verify_wind(workdir / "wind_data", ids=[0]).fields[0]
    assert check.level == "fault" and "seed: the file records" in check.problems[0]
    assert _wind_stage(workdir).returncode != 0


def test_a_changed_forcing_is_a_different_flow(workdir):
    _regenerate(workdir, forcing_rate=HW_WIND.forcing_rate * 1.01)
    check = verify_wind(workdir / "wind_data", ids=[0]).fields[0]
    assert check.level == "different"
    assert check.comparison.first_beyond_frame is not None
    stage = _wind_stage(workdir)
    assert stage.returncode != 0
    log = (workdir / "results" / "logs" / "verify_wind" / "000.log").read_text()
    assert "a different flow: first frame beyond tolerance" in log
