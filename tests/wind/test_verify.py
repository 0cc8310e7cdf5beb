"""`windswarm verify`: every fault of the wind files named with its cause, levels per field."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from windswarm.cli import main as cli
from windswarm.integrity import SUMS_NAME, write_local_record, write_sums
from windswarm.wind import open_field
from windswarm.wind.dataset import INDEX_NAME, WindFileError, field_path, read_index
from windswarm.wind.verify import verify_wind


@pytest.fixture
def wind_copy(small_wind_dir, tmp_path):
    """A private copy of the small dataset (3 fields, ids 0-2) that a test may damage."""
    return shutil.copytree(small_wind_dir, tmp_path / "wind")


def _verify(capsys, *args):
    code = cli(["verify", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def _rewrite(path, change, source=None):
    """Rewrite a wind file as ``change(ds)`` of ``source`` (default: itself), keeping its name."""
    with open_field(source or path) as ds:
        ds = ds.load()
    ds = change(ds)
    path.unlink()
    ds.to_netcdf(path)


def _test_id(data_dir):
    return next(int(r["id"]) for r in read_index(data_dir) if r["split"] == "test")


def test_intact_files_are_bit_identical(small_wind_dir, capsys):
    code, out, err = _verify(capsys, small_wind_dir)
    assert code == 0, err
    assert out.count("bit-identical") == 3 + 1  # three rows and the summary
    assert "OK (3 bit-identical)" in out


def test_a_flipped_byte_is_named(wind_copy, capsys):
    path = field_path(1, wind_copy)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    code, out, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{path}: wrong checksum: bytes altered" in err
    assert "wind_000.nc" not in err and "wind_002.nc" not in err


def test_a_truncated_file_is_named(wind_copy, capsys):
    path = field_path(2, wind_copy)
    path.write_bytes(path.read_bytes()[:1000])
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{path}: truncated (1000 bytes" in err


def test_a_missing_file_is_named(wind_copy, capsys):
    field_path(0, wind_copy).unlink()
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{field_path(0, wind_copy)}: missing" in err


def test_an_extra_file_is_named(wind_copy, capsys):
    stray = field_path(3, wind_copy)  # the smoke probe's stray wind_006.nc, here id 3
    shutil.copy(field_path(0, wind_copy), stray)
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{stray}: extra file: not in {INDEX_NAME}" in err


def test_swapped_files_are_named_as_swapped(wind_copy, capsys):
    a, b = field_path(0, wind_copy), field_path(1, wind_copy)
    tmp = a.with_name("tmp")
    a.rename(tmp)
    b.rename(a)
    tmp.rename(b)
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{a}: swapped with wind_001.nc" in err and f"{b}: swapped with wind_000.nc" in err
    assert "truncated" not in err and "larger" not in err


def test_a_relabelled_split_is_caught(wind_copy, capsys):
    test_id = _test_id(wind_copy)
    index = wind_copy / INDEX_NAME
    lines = index.read_text().splitlines()
    row = next(i for i, line in enumerate(lines) if line.startswith(f"{test_id},"))
    lines[row] = lines[row].replace(",test,", ",train,")
    index.write_text("\n".join(lines) + "\n")
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{index}: wrong checksum: altered after {SUMS_NAME}" in err
    path = field_path(test_id, wind_copy)
    assert f"{path}: split: {INDEX_NAME} says train, the file records test" in err
    # a single-field check (what later stages run) catches it too
    code, _, err = _verify(capsys, wind_copy, "--ids", test_id)
    assert code == 1 and "the file records test" in err


def test_a_deleted_index_row_does_not_hide_its_file(wind_copy, capsys):
    index = wind_copy / INDEX_NAME
    lines = index.read_text().splitlines()
    index.write_text("\n".join(line for line in lines if not line.startswith("1,")) + "\n")
    path = field_path(1, wind_copy)
    path.write_bytes(path.read_bytes()[:5000])  # and the hidden file is damaged
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{path}: extra file: not in {INDEX_NAME}; {SUMS_NAME} lists it, with other bytes" in err
    assert f"{path}: listed in {SUMS_NAME} but has no row in {INDEX_NAME}" in err


def test_a_garbage_index_row_is_a_named_error(wind_copy, capsys):
    index = wind_copy / INDEX_NAME
    index.write_text(index.read_text() + "7,not-a-seed,train\n")
    with pytest.raises(WindFileError, match=rf"{INDEX_NAME}:5: bad row: 3 values"):
        read_index(wind_copy)
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{index}:5: bad row" in err and "Traceback" not in err
    lines = index.read_text().splitlines()
    bad_id = "x" + lines[1][lines[1].index(",") :]
    index.write_text("\n".join(lines[:-1] + [bad_id]) + "\n")
    with pytest.raises(WindFileError, match=r":5: bad row: id 'x' is not"):
        read_index(wind_copy)
    index.write_text("\n".join(lines[:-1] + [lines[1]]) + "\n")
    with pytest.raises(WindFileError, match=r":5: bad row: id 0 repeats line 2"):
        read_index(wind_copy)


def test_a_file_without_a_variable_is_named_by_the_variable(wind_copy, capsys):
    path = field_path(0, wind_copy)
    _rewrite(path, lambda ds: ds.drop_vars("v"))
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{path}: wrong variables: missing v" in err and "truncated" not in err


def test_a_file_of_another_seed_is_named(wind_copy, capsys):
    path = field_path(2, wind_copy)

    def reseed(ds):
        ds.attrs["seed"] = 12345
        return ds

    _rewrite(path, reseed)
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{path}: seed: the file records 12345" in err


def test_locally_regenerated_files_are_graded_by_their_fingerprint(
    small_wind_dir, wind_copy, capsys
):
    path, clean = field_path(1, wind_copy), field_path(1, small_wind_dir)
    rng = np.random.default_rng(0)

    def nudge(scale):
        def change(ds):
            for name in ("u", "v"):
                values = ds[name].values.astype(np.float64)
                noise = rng.standard_normal(values.shape) * scale * values.std()
                ds[name].values = (values + noise).astype(np.float32)
            return ds

        return change

    # round-off sized changes, recorded as written here: equivalent, the pipeline goes on
    _rewrite(path, nudge(1e-7))
    write_local_record(path)
    code, out, err = _verify(capsys, wind_copy)
    assert code == 0, err
    row = next(line for line in out.splitlines() if "wind_001.nc" in line)
    assert "equivalent" in row and "max deviation" in row and "at frame" in row
    assert err.count("equivalent within the tolerance") == 1 and "001" in err
    # the local file corrupted later: caught, although it is not the canonical bytes
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{path}: wrong checksum" in err and "its local record" in err
    # a flow beyond the tolerance, recorded here: different, naming the first frame
    _rewrite(path, nudge(1e-2), source=clean)
    write_local_record(path)
    code, out, err = _verify(capsys, wind_copy)
    assert code == 1
    assert f"{path}: a different flow: first frame beyond tolerance" in err
    assert "frame 0 (t = 0.0 s)" in err


def test_an_altered_fingerprint_reference_is_caught(wind_copy, capsys):
    refs = wind_copy / "fingerprints.nc4"
    refs.write_bytes(refs.read_bytes()[:-10])
    code, _, err = _verify(capsys, wind_copy)
    assert code == 1 and f"{refs}: wrong checksum" in err


def test_checkpoints_get_their_own_report(tmp_path, capsys):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for name in ("a.pt", "b.pt"):
        (folder / name).write_bytes(name.encode() * 100)
    write_sums(folder, [folder / "a.pt", folder / "b.pt"])
    code, out, err = _verify(capsys, "--checkpoints", folder)
    assert code == 0 and f"verify: {folder} OK (2 files" in out
    (folder / "b.pt").write_bytes(b"damaged")
    code, out, err = _verify(capsys, "--checkpoints", folder)
    assert code == 1
    assert f"{folder / 'b.pt'}: wrong checksum" in err
    assert f"1 problem(s) in {folder}" in err
    assert "wind_data" not in out + err and "missing" not in err


def test_wind_and_checkpoints_are_reported_apart(small_wind_dir, tmp_path, capsys):
    folder = tmp_path / "ck"
    folder.mkdir()
    (folder / "a.pt").write_bytes(b"x")
    write_sums(folder, [folder / "a.pt"])
    (folder / "a.pt").write_bytes(b"y")
    code, out, err = _verify(capsys, small_wind_dir, "--checkpoints", folder)
    assert code == 1
    assert f"verify: {small_wind_dir} OK" in out
    assert f"1 problem(s) in {folder}" in err


def test_verify_wind_levels_api(small_wind_dir):
    report = verify_wind(small_wind_dir, ids=[0, 2])
    assert report.ok and [c.level for c in report.fields] == ["bit-identical"] * 2
    report = verify_wind(small_wind_dir, ids=[5])
    assert not report.ok and "id 5 is not in index.csv" in report.all_problems()[0]
