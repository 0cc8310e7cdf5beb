"""ACDD-1.3 / CF-1.11 metadata of the wind files, and custom files labelled as not release files.

The release's files keep the attributes their committed SHA256SUMS pins (regenerating
``wind_006.nc`` with the default profile is byte-identical: see the closing note of issue 25);
every other file (smoke, custom, a 61st seed) says what made it and carries the rest of ACDD.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from windswarm.config import PROJECT_ROOT
from windswarm.wind import release
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import field_path, to_dataset
from windswarm.wind.generate import SOURCE_KEYS, FieldResult

ACDD_ADDED = ("id", "naming_authority", "institution", "time_coverage_start", "acknowledgement")


def run_checker(path, test: str, tmp_path) -> dict:
    """One cchecker.py test on ``path``, its JSON result."""
    report = tmp_path / f"{test.replace(':', '_')}.json"
    checker = shutil.which("cchecker.py")
    cmd = [checker] if checker else [sys.executable, "-m", "compliance_checker.runner"]
    subprocess.run(
        cmd + ["--test", test, "-f", "json", "-o", str(report), str(path)], check=False, timeout=300
    )
    return json.loads(report.read_text())[test]


def failed(result: dict, level: str) -> list[tuple[str, list[str]]]:
    return [(p["name"], p["msgs"]) for p in result[level] if p["value"][0] < p["value"][1]]


def tiny_result(cfg: WindConfig, field_id: int) -> FieldResult:
    """A FieldResult of 3 frames on ``cfg``'s stored grid (only the attributes matter here)."""
    shape = (3, cfg.store_grid, cfg.store_grid)
    zeros = np.zeros(shape, np.float32)
    return FieldResult(
        field_id=field_id, seed=cfg.field_seed(field_id), time=np.arange(3) * cfg.frame_period,
        u=zeros, v=zeros, p=zeros, vorticity=zeros, reynolds_number=np.zeros(3, np.float32),
        scale=1.0, params={k: v for k, v in cfg.__dict__.items() if k not in SOURCE_KEYS},
    )  # fmt: skip


def test_only_the_release_configuration_makes_release_files():
    assert release.is_release(WindConfig(), 6)
    assert release.is_release(replace(WindConfig(), source="fetch", url="http://x"), 59)
    assert not release.is_release(WindConfig(), 60)  # a 61st seed is a custom field
    assert not release.is_release(replace(WindConfig(), forcing_rate=0.5), 6)
    assert not release.is_release(replace(WindConfig(), compression_level=5), 6)  # other bytes


def test_release_files_keep_their_attributes_and_custom_ones_are_labelled():
    cfg = WindConfig()
    rel = to_dataset(tiny_result(cfg, 6), cfg)
    assert rel.attrs["product_version"] == release.DATASET_VERSION
    assert not any(key in rel.attrs for key in ACDD_ADDED)
    assert "coverage_content_type" not in rel["u"].attrs
    committed = PROJECT_ROOT / "wind_data" / "wind_006.nc"
    if committed.exists():  # the same attribute names, in the same order, as the release file
        with xr.open_dataset(committed, decode_times=False) as ds:
            assert list(ds.attrs) == list(rel.attrs)
            assert ds.attrs["source"] == rel.attrs["source"]
    extra = to_dataset(tiny_result(cfg, 60), cfg)  # release parameters, id 60: not the release
    assert extra.attrs["product_version"] == "custom (not a file of release 2)"
    assert "id 60 is not one of its 60 fields" in extra.attrs["source"]
    forced = replace(cfg, forcing_rate=0.5)
    other = to_dataset(tiny_result(forced, 6), forced)
    assert "differ from release 2: forcing_rate=0.5" in other.attrs["source"]
    assert other.attrs["id"] != extra.attrs["id"]  # the id names the configuration
    assert other.attrs["time_coverage_duration"] == "PT0.2S"
    assert other["vorticity"].attrs["coverage_content_type"] == "modelResult"
    assert other["x"].attrs["coverage_content_type"] == "coordinate"


def test_custom_files_pass_acdd_and_cf_checks(small_wind_dir, small_wind_config, tmp_path):
    path = field_path(0, small_wind_dir)  # a real fluidsim field of a custom configuration
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
    assert attrs["product_version"].startswith("custom")
    assert "not a release file" in attrs["source"]
    assert f"n_fields={small_wind_config.n_fields}" in attrs["source"]
    assert attrs["id"].endswith("-000") and attrs["naming_authority"] == "windswarm"
    acdd = run_checker(path, "acdd:1.3", tmp_path)
    high = failed(acdd, "high_priorities")
    # the one high item left: CF has no standard name for the Reynolds number, and an
    # invented one would fail the CF check below
    assert high == [('variable "reynolds_number" missing the following attributes:',
                     ["standard_name"])], high  # fmt: skip
    medium = [m for _, msgs in failed(acdd, "medium_priorities") for m in msgs]
    assert not any(key in m for m in medium for key in ACDD_ADDED), medium
    cf = run_checker(path, "cf:1.11", tmp_path)
    assert cf["high_count"] == 0, failed(cf, "high_priorities")
    warnings = [m for _, msgs in failed(cf, "medium_priorities") for m in msgs]
    assert all("CF-1.11" in m for m in warnings), warnings  # the files declare CF-1.12


@pytest.mark.parametrize("name", ["wind_006.nc"])
def test_release_file_scores_are_recorded(name, tmp_path):
    # the release's files are frozen: report, not change, what the checkers say of them
    path = PROJECT_ROOT / "wind_data" / name
    if not path.exists():
        pytest.skip(f"{path} not present")
    cf = run_checker(path, "cf:1.11", tmp_path)
    assert cf["high_count"] == 0, failed(cf, "high_priorities")
    acdd = run_checker(path, "acdd:1.3", tmp_path)
    assert acdd["high_priorities"] and acdd["scored_points"] < acdd["possible_points"]
    missing = {m for _, msgs in failed(acdd, "high_priorities") for m in msgs}
    assert missing == {"coverage_content_type", "standard_name"}
