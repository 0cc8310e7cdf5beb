"""Flow fingerprints: small, exact on the same field, and refusing another flow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from windswarm.wind import open_field
from windswarm.wind.dataset import field_path, read_index
from windswarm.wind.fingerprint import (
    BLOCKS,
    FINGERPRINT_NAME,
    TOLERANCE,
    compare,
    deviation,
    fingerprint,
    reference_fingerprint,
    write_fingerprints,
)

REPO = Path(__file__).resolve().parents[2]


def _field(data_dir, field_id):
    with open_field(field_path(field_id, data_dir)) as ds:
        return ds.load()


def test_fingerprint_layout(small_wind_dir, small_wind_config):
    fp = fingerprint(_field(small_wind_dir, 0))
    n_frames = small_wind_config.n_frames
    assert fp["mean"].shape == fp["std"].shape == (4, n_frames)
    n_blocks = int(np.ceil(n_frames / 10))  # one block frame a second
    assert fp["block_velocity"].shape == (2, n_blocks, BLOCKS, BLOCKS)
    assert all(fp[v].dtype == np.float32 for v in ("mean", "std", "block_velocity"))
    assert float(fp["std"].sel(stat="u")[0]) > 0.1  # a moving flow


def test_the_same_field_deviates_by_zero_and_another_seed_is_refused(small_wind_dir):
    ref = fingerprint(_field(small_wind_dir, 0))
    assert np.all(deviation(fingerprint(_field(small_wind_dir, 0)), ref) == 0)
    other = compare(fingerprint(_field(small_wind_dir, 1)), ref)
    assert other.level == "different" and other.first_beyond_frame == 0
    assert deviation(fingerprint(_field(small_wind_dir, 1)), ref).min() > 100 * TOLERANCE


def test_a_local_change_is_found_at_its_frame(small_wind_dir):
    ds = _field(small_wind_dir, 2)
    ref = fingerprint(ds)
    u = ds["u"].values.copy()
    u[40, :8, :8] *= 1.001  # 1e-3 in one 1-s block frame (t = 4 s)
    ds["u"].values = u
    result = compare(fingerprint(ds), ref)
    assert result.level == "different"
    assert result.first_beyond_frame == 40 and result.first_beyond_time == pytest.approx(4.0)
    assert "frame 40 (t = 4.0 s)" in result.describe()
    # a float32 round-off change everywhere stays equivalent
    ds["u"].values = np.nextafter(u, np.float32(np.inf), dtype=np.float32)
    ds["u"].values[40, :8, :8] /= 1.001
    assert compare(fingerprint(ds), ref).level == "equivalent"


def test_written_fingerprints_read_back(small_wind_dir, tmp_path):
    prints = {i: fingerprint(_field(small_wind_dir, i)) for i in (0, 2)}
    path = write_fingerprints(prints, tmp_path / FINGERPRINT_NAME)
    back = reference_fingerprint(path, 2)
    assert np.array_equal(back["block_velocity"].values, prints[2]["block_velocity"].values)
    assert reference_fingerprint(path, 1) is None


def test_the_reference_of_a_data_dir_covers_its_index(small_wind_dir):
    path = small_wind_dir / FINGERPRINT_NAME
    for row in read_index(small_wind_dir):
        assert reference_fingerprint(path, int(row["id"])) is not None


def test_the_committed_reference_is_small():
    path = REPO / "wind_data" / FINGERPRINT_NAME
    if not path.is_file():
        pytest.skip("no committed wind_data/fingerprints.nc4")
    assert path.stat().st_size < 5e6
    ids = [int(r["id"]) for r in read_index(REPO / "wind_data")]
    assert all(reference_fingerprint(path, i) is not None for i in ids[:: max(1, len(ids) // 6)])
