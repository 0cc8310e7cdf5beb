"""Turbulent wind fields (:mod:`windswarm.wind`)
==============================================

.. autosummary::

   generate   fluidsim ns2d runs -> CF netCDF files ``wind_{id:03d}.nc``
   dataset    open, index, checksum and verify the files
   sampler    periodic bilinear / linear-in-time sampling in NumPy (``interp_periodic``)
   bank       batched sampling of a stack of fields in torch (``WindBank``)
   catalog    the dataset (or a split) as one lazy xarray.Dataset; normalisation statistics
   fetch      download a release (checked, resumed) with its manifests; pack a release
   release    provenance attributes and the download address of a dataset release
   zarrstore  a split as one consolidated Zarr store for plain xarray (``export_zarr``)
   commands   the ``windswarm generate-wind | index-wind | verify`` commands

This package is the light reader: importing it and using :func:`open_field`,
:func:`open_dataset`, :func:`split_ids`, :class:`WindField`, :func:`interp_periodic`,
:func:`verify_wind` and :func:`fetch` needs NumPy, xarray and netCDF4 only (``pip install
.``). torch and numba load with :class:`WindBank`, fluidsim with the generator.
"""

from windswarm.wind.sampler import WindField, WindGridError, WindQueryError, interp_periodic


def open_field(path_or_id, data_dir=None):
    """Open one wind file lazily as an :class:`xarray.Dataset` (see :mod:`.dataset`)."""
    from windswarm.wind.dataset import open_field as _open

    return _open(path_or_id, data_dir=data_dir)


def split_ids(data_dir, split):
    """Ids of the fields of ``split`` ("train" or "test") in ``index.csv`` (see :mod:`.dataset`)."""
    from windswarm.wind.dataset import split_ids as _split_ids

    return _split_ids(data_dir, split)


def open_dataset(data_dir="wind_data", split=None, ids=None):
    """Open the fields of ``data_dir`` (or one split) as one lazy dataset (see :mod:`.catalog`)."""
    from windswarm.wind.catalog import open_dataset as _open_dataset

    return _open_dataset(data_dir, split=split, ids=ids)


def verify_wind(data_dir, ids=None, deep=True, present=False):
    """Check the files of ``data_dir`` against its manifests (see :mod:`.verify`)."""
    from windswarm.wind.verify import verify_wind as _verify

    return _verify(data_dir, ids=ids, deep=deep, present=present)


def export_zarr(data_dir, out, split=None, ids=None):
    """Write the fields of ``data_dir`` as one Zarr store (needs zarr; :mod:`.zarrstore`)."""
    from windswarm.wind.zarrstore import export_zarr as _export

    return _export(data_dir, out, split=split, ids=ids)


def fetch(url=None, dest="wind_data", ids=None, split=None, **kwargs):
    """Download a release's files and manifests into ``dest`` (see :mod:`.fetch`)."""
    from windswarm.wind.fetch import fetch as _fetch

    return _fetch(url, dest, ids=ids, split=split, **kwargs)


_LAZY = {
    "WindBank": "windswarm.wind.bank",  # torch, numba
    "kinetic_energy": "windswarm.wind.spectral",
    "energy_spectrum": "windswarm.wind.spectral",
    "WindFrames": "windswarm.wind.frames",  # torch
}


def __getattr__(name: str):
    # heavy or rarely used names load on first use, so `import windswarm.wind` stays light
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "open_field",
    "open_dataset",
    "split_ids",
    "verify_wind",
    "fetch",
    "export_zarr",
    "interp_periodic",
    "kinetic_energy",
    "energy_spectrum",
    "WindField",
    "WindBank",
    "WindFrames",
    "WindQueryError",
    "WindGridError",
]
