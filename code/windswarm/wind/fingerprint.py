"""Flow fingerprints: is a regenerated field the same flow? (:mod:`windswarm.wind.fingerprint`)
=============================================================================================

A chaotic spectral simulation cannot promise equal bits across hardware: FFT round-off
differs in the last bit and turbulence amplifies it. The sha256 of a file answers "is this
the file that was written?"; a fingerprint answers "is this the same flow?". Per field it
keeps, in float32,

- per frame (every 0.1 s): the spatial mean and standard deviation of ``u``, ``v``, ``p``
  and ``vorticity`` (8 numbers a frame);
- every second: the velocity averaged over 8 x 8 blocks of the domain (1.25 m blocks at
  10 m), both components.

About 39 kB a field, 2.3 MB for the 60 default fields, in one netCDF-4 file
``fingerprints.nc4`` beside ``index.csv``.

:func:`deviation` compares a field with its reference fingerprint frame by frame, as a
dimensionless number: the largest difference of a statistic divided by the reference
standard deviation of that variable in that frame, and of a block velocity divided by the
reference rms speed of that frame. :data:`TOLERANCE` bounds it; its value is measured in
``docs/wind_verification.md`` (FFTW planned without SIMD codelets stays below 1.1e-7 over
the 60 s window; a 1e-3 perturbation of the initial field, +1 % forcing and another seed
are above 2e-2 at every frame).

.. autosummary::

   fingerprint
   write_fingerprints
   reference_fingerprint
   deviation
   compare
   Comparison
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from windswarm.integrity import atomic_to_netcdf

FINGERPRINT_NAME = "fingerprints.nc4"  # netCDF-4; not *.nc, which are the fields (git-ignored)
STAT_VARIABLES = ("u", "v", "p", "vorticity")
BLOCKS = 8
"""Coarse blocks per side of the block-averaged velocity."""
BLOCK_PERIOD_S = 1.0
"""Time between block-averaged velocity frames, s."""
TOLERANCE = 1e-5
"""Largest accepted :func:`deviation` of an equivalent field (dimensionless, all frames).

Measured (docs/wind_verification.md, default field 005, 60.5 s): other FFTW planning
(FFTW_UNALIGNED) reaches at most 1.1e-7 (at 54.1 s); a 1e-3 perturbation of the initial
field, a 1 % change of the forcing rate and another seed are at least 2.1e-2 at every
frame. 1e-5 sits a factor 90 above the first and 2000 below the others."""


def fingerprint(ds: xr.Dataset) -> xr.Dataset:
    """The fingerprint of one field.

    Parameters
    ----------
    ds : xarray.Dataset
        A wind field (``u``, ``v``, ``p``, ``vorticity`` on (time, y, x), time in s).

    Returns
    -------
    xarray.Dataset
        ``mean`` and ``std`` (stat, time) of each variable in its own units, and
        ``block_velocity`` (component, block_time, block_y, block_x) in m s-1, float32.
    """
    n = ds.sizes["x"]
    if n % BLOCKS or ds.sizes["y"] != n:
        raise ValueError(f"fingerprint: grid {ds.sizes['y']} x {n} is not square in {BLOCKS}s")
    time = ds["time"].values
    period = float(time[1] - time[0])
    step = int(round(BLOCK_PERIOD_S / period))
    means, stds = [], []
    for name in STAT_VARIABLES:
        values = ds[name].values.astype(np.float64)
        means.append(values.mean(axis=(1, 2)))
        stds.append(values.std(axis=(1, 2)))
    b = n // BLOCKS
    blocks = []
    for name in ("u", "v"):
        values = ds[name].values[::step].astype(np.float64)
        blocks.append(values.reshape(-1, BLOCKS, b, BLOCKS, b).mean(axis=(2, 4)))
    f32 = np.float32
    return xr.Dataset(
        {
            "mean": (("stat", "time"), np.array(means, dtype=f32)),
            "std": (("stat", "time"), np.array(stds, dtype=f32)),
            "block_velocity": (
                ("component", "block_time", "block_y", "block_x"),
                np.array(blocks, dtype=f32),
                {"units": "m s-1", "long_name": f"velocity averaged over {b} x {b} nodes"},
            ),
        },
        coords={
            "stat": ("stat", list(STAT_VARIABLES)),
            "component": ("component", ["u", "v"]),
            "time": ("time", time, {"units": "s"}),
            "block_time": ("block_time", time[::step], {"units": "s"}),
        },
    )


def write_fingerprints(fingerprints: dict[int, xr.Dataset], path: str | Path) -> Path:
    """Write the fingerprints of several fields (id -> :func:`fingerprint`) as one netCDF file.

    Written atomically (temporary file beside ``path``, then renamed).
    """
    path = Path(path)
    ids = sorted(fingerprints)
    combined = xr.concat([fingerprints[i] for i in ids], dim="field", coords="minimal")
    combined = combined.assign_coords(field=("field", np.array(ids, dtype=np.int32)))
    combined.attrs = {
        "title": "windswarm wind-field fingerprints (reference for regenerated fields)",
        "comment": "see windswarm.wind.fingerprint and docs/wind_verification.md",
        "tolerance": TOLERANCE,
    }
    encoding = {v: {"zlib": True, "complevel": 4} for v in ("mean", "std", "block_velocity")}
    atomic_to_netcdf(combined, path, encoding)
    return path


def reference_fingerprint(path: str | Path, field_id: int) -> xr.Dataset | None:
    """The recorded fingerprint of ``field_id`` in ``path``, or None when it has none."""
    with xr.open_dataset(path, engine="netcdf4", cache=False) as refs:
        if field_id not in refs["field"].values:
            return None
        return refs.sel(field=field_id).load()


def deviation(new: xr.Dataset, ref: xr.Dataset) -> np.ndarray:
    """Dimensionless deviation of fingerprint ``new`` from ``ref``, one value per frame.

    Per frame, the largest of |mean or std difference| / reference std of each variable and,
    at the block frames, |block velocity difference| / reference rms speed. Infinite at every
    frame when the shapes differ (another grid or window is never the same flow).
    """
    if new["mean"].shape != ref["mean"].shape or (
        new["block_velocity"].shape != ref["block_velocity"].shape
    ):
        return np.full(ref.sizes["time"], np.inf)
    mean_r, std_r = ref["mean"].values.astype(np.float64), ref["std"].values.astype(np.float64)
    scale = np.maximum(std_r, np.finfo(np.float32).tiny)
    stat_dev = np.maximum(
        np.abs(new["mean"].values - mean_r) / scale, np.abs(new["std"].values - std_r) / scale
    ).max(axis=0)
    u, v = STAT_VARIABLES.index("u"), STAT_VARIABLES.index("v")
    rms_speed = np.sqrt(mean_r[u] ** 2 + std_r[u] ** 2 + mean_r[v] ** 2 + std_r[v] ** 2)
    step = int(round(BLOCK_PERIOD_S / float(ref["time"][1] - ref["time"][0])))
    block_diff = np.abs(new["block_velocity"].values - ref["block_velocity"].values)
    block_dev = block_diff.max(axis=(0, 2, 3)) / rms_speed[::step]
    dev = stat_dev.copy()
    dev[::step] = np.maximum(dev[::step], block_dev)
    return np.where(np.isfinite(dev), dev, np.inf)


@dataclass
class Comparison:
    """A field compared with its reference fingerprint."""

    level: str
    """"equivalent" (every frame within the tolerance) or "different"."""
    max_deviation: float
    max_frame: int
    max_time: float
    first_beyond_frame: int | None
    """First frame whose deviation exceeds the tolerance (None when equivalent)."""
    first_beyond_time: float | None
    tolerance: float

    def describe(self) -> str:
        if self.level == "equivalent":
            return (
                f"max deviation {self.max_deviation:.2g} at frame {self.max_frame} "
                f"(t = {self.max_time:.1f} s), tolerance {self.tolerance:.0e}"
            )
        dev = self.max_deviation
        return (
            f"first frame beyond tolerance {self.tolerance:.0e}: frame {self.first_beyond_frame} "
            f"(t = {self.first_beyond_time:.1f} s); max deviation {dev:.2g} at frame "
            f"{self.max_frame}"
        )


def compare(new: xr.Dataset, ref: xr.Dataset, tolerance: float = TOLERANCE) -> Comparison:
    """Compare fingerprint ``new`` with ``ref``: equivalent within ``tolerance``, or different."""
    dev = deviation(new, ref)
    time = ref["time"].values
    k = int(np.argmax(dev))
    beyond = np.flatnonzero(dev > tolerance)
    first = int(beyond[0]) if beyond.size else None
    return Comparison(
        level="different" if beyond.size else "equivalent",
        max_deviation=float(dev[k]),
        max_frame=k,
        max_time=float(time[k]),
        first_beyond_frame=first,
        first_beyond_time=None if first is None else float(time[first]),
        tolerance=tolerance,
    )
