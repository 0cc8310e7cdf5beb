"""Wind files: writing, opening, indexing and verifying (:mod:`windswarm.wind.dataset`)
=====================================================================================

One CF-1.12 / ACDD-1.3 netCDF-4 file per field, ``wind_{id:03d}.nc``, dims
(time, y, x), float32, chunked by frame and compressed. A data directory also holds

- ``index.csv``: one row per field (id, seed, split, parameters, sha256, content hash,
  bytes, max speed, mean Re), the only record of the train/test split;
- ``fingerprints.nc4``: a small flow fingerprint per field (:mod:`.fingerprint`), the
  reference a field regenerated on other hardware is compared with;
- ``SHA256SUMS``: the sha256 of the files, the index and the fingerprints, in
  ``sha256sum -c`` format.

Two checksums because the bytes of a netCDF file depend on the library that wrote it,
while :func:`content_hash` depends only on the array values. Verification (integrity and
reproducibility levels) is :mod:`.verify`.

.. autosummary::

   write_field
   open_field
   content_hash
   write_index
   read_index
   units_problem
"""

from __future__ import annotations

import csv
import hashlib
from pathlib import Path

import numpy as np
import xarray as xr

from windswarm.integrity import SUMS_NAME, atomic_to_netcdf, atomic_write_text, file_sha256
from windswarm.wind.config import AIR_DENSITY, AIR_DYNAMIC_VISCOSITY, WindConfig
from windswarm.wind.generate import FieldResult
from windswarm.wind.release import COVERAGE_CONTENT_TYPE, custom_attrs, is_release, provenance_attrs

DATA_VARIABLES = ("u", "v", "p", "vorticity", "reynolds_number")
HASHED_VARIABLES = ("time", "y", "x") + DATA_VARIABLES
INDEX_NAME = "index.csv"
NOMINAL_EPOCH = "2000-01-01 00:00:00"  # CF time needs an epoch; only differences are meaningful
INDEX_COLUMNS = (
    "id", "seed", "split", "scale", "sim_grid", "store_grid", "n_frames", "frame_period_s",
    "forcing_rate_m2_s3", "viscosity_m2_s", "sha256", "content_hash", "bytes",
    "max_speed_m_s", "mean_reynolds_number",
)  # fmt: skip


def field_path(field_id: int, data_dir: str | Path) -> Path:
    return Path(data_dir) / f"wind_{field_id:03d}.nc"


def _data_variables(result: FieldResult, cfg: WindConfig) -> dict:
    """u, v, p, vorticity (time, y, x) and the Reynolds number (time) with their CF attributes."""
    dims = ("time", "y", "x")
    return {
        "u": (dims, result.u, {
            "standard_name": "x_wind", "long_name": "wind velocity, x component",
            "units": "m s-1"}),
        "v": (dims, result.v, {
            "standard_name": "y_wind", "long_name": "wind velocity, y component",
            "units": "m s-1"}),
        "p": (dims, result.p, {
            "standard_name": "air_pressure_anomaly",
            "long_name": "static pressure of the incompressible flow, zero spatial mean",
            "units": "Pa",
            "comment": "Solution of lap(p) = 2 rho (du/dx dv/dy - du/dy dv/dx) with "
            f"rho = {AIR_DENSITY} kg m-3, computed spectrally from u and v."}),
        "vorticity": (dims, result.vorticity, {
            "standard_name": "atmosphere_relative_vorticity",
            "long_name": "vorticity dv/dx - du/dy", "units": "s-1"}),
        "reynolds_number": (("time",), result.reynolds_number, {
            "long_name": "Reynolds number rho mean|u| L / mu",
            "units": "1",
            "comment": f"rho = {AIR_DENSITY} kg m-3, mu = {AIR_DYNAMIC_VISCOSITY} Pa s, "
            f"L = {cfg.domain_length} m, mean over the stored grid nodes."}),
    }  # fmt: skip


def _coordinates(result: FieldResult, cfg: WindConfig) -> dict:
    """time (CF, nominal epoch), time_s (plain seconds), y and x (m) with their attributes."""
    n = cfg.store_grid
    coord = np.arange(n) * (cfg.domain_length / n)
    return {
        "time": ("time", result.time, {
            "standard_name": "time", "long_name": "time since the start of the episode window",
            "units": f"seconds since {NOMINAL_EPOCH}", "calendar": "proleptic_gregorian",
            "units_metadata": "leap_seconds: none",
            "axis": "T",
            "comment": "The epoch is nominal: time is seconds from the episode start, "
            f"which follows {cfg.spinup} s of spin-up. The auxiliary coordinate time_s "
            "holds the same seconds as plain numbers."}),
        "time_s": ("time", result.time, {
            "long_name": "time since the start of the episode window, in seconds",
            "units": "s",
            "comment": "Same instants as time, without the nominal epoch: what plain "
            "xarray.open_dataset users select on (ds.swap_dims(time='time_s'))."}),
        "y": ("y", coord, {
            "standard_name": "projection_y_coordinate", "long_name": "y position",
            "units": "m", "axis": "Y"}),
        "x": ("x", coord, {
            "standard_name": "projection_x_coordinate", "long_name": "x position",
            "units": "m", "axis": "X"}),
    }  # fmt: skip


def _global_attrs(result: FieldResult, cfg: WindConfig) -> dict:
    """The CF/ACDD global attributes that every file carries (release files: all of them)."""
    params = {f"param_{k}": v for k, v in result.params.items()}
    return {
        "Conventions": "CF-1.12, ACDD-1.3",
        "title": f"windswarm turbulent 2-D wind field {result.field_id:03d}",
        "summary": (
            "Forced 2-D incompressible Navier-Stokes turbulence on a periodic "
            f"{cfg.domain_length} m square (fluidsim ns2d, pseudo-spectral, RK4), for the "
            "reproduction of Patino et al., RA-L 2023. Static pressure from the Poisson equation."
        ),
        "keywords": "turbulence, wind, Navier-Stokes, aerial robots, swarm",
        "license": "CC-BY-4.0",
        "source": "fluidsim ns2d (https://fluidsim.readthedocs.io), windswarm.wind.generate",
        "references": "Patino, Mayya, Calderon, Daniilidis, Saldana, IEEE RA-L 2023",
        "history": "generated by `windswarm generate-wind`",
        "creator_name": "windswarm contributors",
        "processing_level": "model output",
        "field_id": result.field_id,
        "seed": result.seed,
        "split": cfg.split_of(result.field_id),
        "similarity_scale": result.scale,
        "frame_period_s": cfg.frame_period,
        "domain_length_x_m": cfg.domain_length,
        "domain_length_y_m": cfg.domain_length,
        "air_density_kg_m3": AIR_DENSITY,
        **provenance_attrs(),
        **params,
    }


def to_dataset(result: FieldResult, cfg: WindConfig) -> xr.Dataset:
    """The CF/ACDD dataset of one simulated field."""
    ds = xr.Dataset(_data_variables(result, cfg), coords=_coordinates(result, cfg))
    ds.attrs = _global_attrs(result, cfg)
    if not is_release(cfg, result.field_id):
        # release 2's files keep their attributes (SHA256SUMS pins their bytes); every other
        # file says what made it and carries the rest of ACDD-1.3 (windswarm.wind.release)
        ds.attrs.update(custom_attrs(cfg, result.field_id, result.time))
        for name, kind in COVERAGE_CONTENT_TYPE.items():
            ds[name].attrs["coverage_content_type"] = kind
    return ds


def write_field(result: FieldResult, cfg: WindConfig, path: str | Path) -> Path:
    """Write a field atomically (temporary file in the same folder, then rename).

    Temporary files of this path left by a killed writer (``.NAME.tmpPID`` of a process
    that is gone) are removed first.
    """
    from windswarm.wind.generate import pid_alive

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{path.name}.tmp*"):
        pid = stale.name.rsplit(".tmp", 1)[1]
        if pid.isdigit() and not pid_alive(int(pid)):
            stale.unlink(missing_ok=True)
    ds = to_dataset(result, cfg)
    n = cfg.store_grid
    encoding = {
        name: {"zlib": True, "complevel": cfg.compression_level, "shuffle": True,
               "chunksizes": (1, n, n), "dtype": "float32"}
        for name in ("u", "v", "p", "vorticity")
    }  # fmt: skip
    encoding["reynolds_number"] = {"dtype": "float32", "_FillValue": None}
    encoding.update({name: {"_FillValue": None} for name in ("time", "time_s", "y", "x")})
    atomic_to_netcdf(ds, path, encoding)
    return path


class WindFileError(ValueError):
    """A wind file that is missing, unreadable or not what the index says."""


class WindUnitsError(WindFileError):
    """A variable whose ``units`` attribute is not the dataset's (m s-1 for u, v; Pa for p)."""


UNITS = {"u": "m s-1", "v": "m s-1", "p": "Pa"}
"""The dataset's units of the sampled variables (CF/UDUNITS spelling)."""
_SPELLINGS = {
    "m s-1": {"m s-1", "m/s", "m s^-1", "m s**-1", "m.s-1", "m*s-1", "m*s^-1", "ms-1",
              "meter/second", "metre/second", "meters/second", "metres/second",
              "meter second-1", "metre second-1", "meters per second", "metres per second"},
    "Pa": {"pa", "pascal", "pascals", "n m-2", "n/m2", "n/m^2", "n m^-2", "kg m-1 s-2"},
}  # fmt: skip
"""Accepted spellings (lower case, single spaces) of each unit: UDUNITS' equivalents."""


def units_problem(name: str, units: object) -> str | None:
    """What is wrong with the ``units`` of variable ``name`` (u, v or p), or None."""
    expected = UNITS[name]
    if units is None:
        return f"variable {name} has no units attribute (the dataset's are {expected})"
    spelling = " ".join(str(units).strip().lower().split())
    if spelling in _SPELLINGS[expected] or spelling == expected.lower():
        return None
    return (
        f"variable {name} has units {str(units)!r}, not {expected} (the dataset's units; "
        "convert the values, never relabel them)"
    )


def resolve(path_or_id: str | Path | int, data_dir: str | Path | None = None) -> Path:
    if isinstance(path_or_id, int | np.integer):
        return field_path(int(path_or_id), data_dir or "wind_data")
    return Path(path_or_id)


def open_field(path_or_id: str | Path | int, data_dir: str | Path | None = None) -> xr.Dataset:
    """Open one wind file lazily.

    Parameters
    ----------
    path_or_id : str, Path or int
        A file path, or a field id looked up as ``wind_{id:03d}.nc`` in ``data_dir``.
    data_dir : str or Path, optional
        Data directory for ids (default ``wind_data``).

    Returns
    -------
    xarray.Dataset
        ``u``, ``v`` (m s-1), ``p`` (Pa), ``vorticity`` (s-1) on (time, y, x) and
        ``reynolds_number`` (time); values are read on access.

    Raises
    ------
    WindFileError
        Naming the file when it is missing, unreadable or lacks a variable.
    WindUnitsError
        Naming the file, the variable and its unit when ``u``, ``v`` or ``p`` is not in
        the dataset's units (m s-1, Pa; equivalent spellings such as ``m/s`` accepted).
    """
    path = resolve(path_or_id, data_dir)
    if not path.is_file():
        raise WindFileError(f"{path}: wind file not found")
    try:
        ds = xr.open_dataset(path, engine="netcdf4", decode_times=False, cache=False)
    except Exception as exc:  # netCDF4 raises OSError/RuntimeError variants
        raise WindFileError(f"{path}: not a readable netCDF file ({exc})") from exc
    missing = [v for v in DATA_VARIABLES if v not in ds.variables]
    if missing:
        ds.close()
        raise WindFileError(f"{path}: wrong variables: missing {', '.join(missing)}")
    # a file in other units (cm s-1, hPa) would be sampled as m s-1 and Pa without a word
    for name in UNITS:
        problem = units_problem(name, ds[name].attrs.get("units"))
        if problem:
            ds.close()
            raise WindUnitsError(f"{path}: {problem}")
    return ds


def content_hash(ds: xr.Dataset) -> str:
    """sha256 of the array values (name, dtype, shape, C-order bytes), engine-independent."""
    h = hashlib.sha256()
    for name in HASHED_VARIABLES:
        values = np.ascontiguousarray(ds[name].values)
        h.update(f"{name}:{values.dtype.str}:{values.shape};".encode())
        h.update(values.tobytes())
    return h.hexdigest()


def index_row(path: Path) -> dict[str, object]:
    with open_field(path) as ds:
        a = ds.attrs
        speed = np.sqrt(ds["u"].values ** 2 + ds["v"].values ** 2)
        return {
            "id": int(a["field_id"]),
            "seed": int(a["seed"]),
            "split": a["split"],
            "scale": f"{float(a['similarity_scale']):.6f}",
            "sim_grid": int(a["param_sim_grid"]),
            "store_grid": ds.sizes["x"],
            "n_frames": ds.sizes["time"],
            "frame_period_s": float(a["frame_period_s"]),
            "forcing_rate_m2_s3": f"{float(a['param_forcing_rate']):.6g}",
            "viscosity_m2_s": f"{float(a['param_viscosity']):.6g}",
            "sha256": file_sha256(path),
            "content_hash": content_hash(ds),
            "bytes": path.stat().st_size,
            "max_speed_m_s": f"{float(speed.max()):.4f}",
            "mean_reynolds_number": f"{float(ds['reynolds_number'].mean()):.6g}",
        }


def compute_index(paths: list[str | Path]) -> list[dict[str, object]]:
    """Index rows of ``paths``, sorted by id."""
    return sorted((index_row(Path(p)) for p in paths), key=lambda r: r["id"])


def write_index(paths: list[str | Path], data_dir: str | Path) -> list[dict[str, object]]:
    """Write the reference of ``paths`` into ``data_dir``: a new reference, never a check.

    ``index.csv`` (rows sorted by id), ``fingerprints.nc4`` (the flow fingerprint of each
    field, :mod:`windswarm.wind.fingerprint`) and ``SHA256SUMS`` (the files, the index
    and the fingerprints, so that an edited index is caught like an altered file).
    """
    from windswarm.wind.fingerprint import FINGERPRINT_NAME, fingerprint, write_fingerprints

    data_dir = Path(data_dir)
    rows = compute_index(paths)
    prints = {}
    for path in paths:
        with open_field(path) as ds:
            prints[int(ds.attrs["field_id"])] = fingerprint(ds.load())
    write_fingerprints(prints, data_dir / FINGERPRINT_NAME)
    lines = [",".join(INDEX_COLUMNS)]
    lines += [",".join(str(r[c]) for c in INDEX_COLUMNS) for r in rows]
    atomic_write_text(data_dir / INDEX_NAME, "\n".join(lines) + "\n")
    sums = "".join(f"{r['sha256']}  {field_path(int(r['id']), '.').name}\n" for r in rows)
    for name in (FINGERPRINT_NAME, INDEX_NAME):
        sums += f"{file_sha256(data_dir / name)}  {name}\n"
    atomic_write_text(data_dir / SUMS_NAME, sums)
    return rows


def _check_row(row: dict[str, str | None]) -> str | None:
    """What is wrong with one index row, or None."""
    if None in row or any(row[c] is None for c in INDEX_COLUMNS):
        n = sum(row[c] is not None for c in INDEX_COLUMNS) + len(row.get(None) or ())
        return f"{n} values, expected {len(INDEX_COLUMNS)} columns"
    for column in ("id", "seed", "sim_grid", "store_grid", "n_frames", "bytes"):
        if not row[column].isdigit():
            return f"{column} {row[column]!r} is not a non-negative integer"
    for column in ("scale", "frame_period_s", "forcing_rate_m2_s3", "viscosity_m2_s",
                   "max_speed_m_s", "mean_reynolds_number"):  # fmt: skip
        try:
            float(row[column])
        except ValueError:
            return f"{column} {row[column]!r} is not a number"
    if row["split"] not in ("train", "test"):
        return f"split {row['split']!r} is neither 'train' nor 'test'"
    for column in ("sha256", "content_hash"):
        value = row[column]
        if len(value) != 64 or any(c not in "0123456789abcdef" for c in value):
            return f"{column} {value[:20]!r} is not a sha256 hex digest"
    return None


def _no_index(data_dir: Path) -> str:
    """Why ``data_dir`` has no index, with advice that loses nothing."""
    if not data_dir.exists():
        return f"{data_dir}: no such folder (give the wind folder that holds {INDEX_NAME})"
    if not data_dir.is_dir():
        return (
            f"{data_dir}: a file, not a wind folder (give the folder that holds it and "
            f"{INDEX_NAME})"
        )
    return (
        f"{data_dir / INDEX_NAME}: index not found: `windswarm fetch --dest {data_dir}` brings "
        "the release's index with its files; for fields you generated yourself, "
        "`windswarm index-wind` writes one"
    )


def read_index(data_dir: str | Path) -> list[dict[str, str]]:
    """Rows of ``index.csv`` as dicts of strings, each row checked.

    Raises
    ------
    WindFileError
        Naming the file and line of a missing column, a malformed row (wrong number of
        values, a non-numeric id, an unknown split, a bad hash) or a repeated id.
    """
    data_dir = Path(data_dir)
    path = data_dir / INDEX_NAME
    if not path.is_file():
        raise WindFileError(_no_index(data_dir))
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = set(INDEX_COLUMNS) - set(reader.fieldnames or ())
        if missing:
            raise WindFileError(f"{path}:1: missing column(s) {sorted(missing)}")
        rows, seen = [], {}
        for row in reader:
            problem = _check_row(row)
            if problem is None and row["id"] in seen:
                problem = f"id {row['id']} repeats line {seen[row['id']]}"
            if problem:
                raise WindFileError(f"{path}:{reader.line_num}: bad row: {problem}")
            seen[row["id"]] = reader.line_num
            rows.append(row)
    return rows


def split_ids(data_dir: str | Path, split: str) -> list[int]:
    """Ids of the fields of ``split`` ("train" or "test") recorded in ``index.csv``."""
    ids = [int(r["id"]) for r in read_index(data_dir) if r["split"] == split]
    if not ids:
        raise WindFileError(f"{Path(data_dir) / INDEX_NAME}: no field in split {split!r}")
    return ids


def check_against_index(paths: list[str | Path]) -> list[dict[str, object]]:
    """Check wind files about to be used against the index of their folder.

    A file in a folder with ``index.csv`` must be the file recorded there: its size and
    sha256 those of its index row, or of its local record when it was regenerated here
    (:func:`windswarm.integrity.write_local_record`). Files in a folder without an index
    (a single file handed to a plot) are not checked.

    Parameters
    ----------
    paths : list of str or Path
        ``wind_XXX.nc`` files.

    Returns
    -------
    list of dict
        Per checked file: ``file``, ``bytes``, ``sha256`` and ``against`` (``index.csv`` or
        ``local record``), for the caller's record of what it used.

    Raises
    ------
    WindFileError
        Naming the file, its size and sha256 and what the index says, when it is not the
        recorded file (another file copied in, altered or truncated bytes, another unit).
    """
    from windswarm.integrity import read_local_record

    used, indexes = [], {}
    for path in map(Path, paths):
        folder = path.parent
        if not (folder / INDEX_NAME).is_file():
            continue
        if folder not in indexes:
            indexes[folder] = {field_path(int(r["id"]), ".").name: r for r in read_index(folder)}
        row = indexes[folder].get(path.name)
        if row is None:
            raise WindFileError(f"{path}: no row in {folder / INDEX_NAME}")
        size, digest = path.stat().st_size, file_sha256(path)
        record = read_local_record(path)
        if size == int(row["bytes"]) and digest == row["sha256"]:
            against = INDEX_NAME
        elif record is not None and digest == record["sha256"]:
            against = "local record"
        else:
            raise WindFileError(
                f"{path}: not the file {folder / INDEX_NAME} records ({size} bytes, sha256 "
                f"{digest[:12]}...; the index says {row['bytes']} bytes, {row['sha256'][:12]}..."
                f"{' and no local record matches' if record else ''}): "
                f"`windswarm verify {folder} --ids {int(row['id'])}` names the cause"
            )
        used.append({"file": str(path), "bytes": size, "sha256": digest, "against": against})
    return used
