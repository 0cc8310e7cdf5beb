"""Turbulent wind fields (:mod:`windswarm.wind`)
==============================================

.. autosummary::

   generate   fluidsim ns2d runs -> CF netCDF files ``wind_{id:03d}.nc``
   dataset    open, index, checksum and verify the files
   sampler    periodic bilinear / linear-in-time sampling (NumPy and torch)
   catalog    the dataset (or a split) as one lazy xarray.Dataset; normalisation statistics
   fetch      download the canonical files (pooch, checked, resumed); pack a release
   release    provenance attributes of a dataset release
   commands   the ``windswarm generate-wind | index-wind | verify`` commands
"""

from windswarm.wind.sampler import WindBank, WindField, WindGridError, WindQueryError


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


__all__ = [
    "open_field",
    "open_dataset",
    "split_ids",
    "WindField",
    "WindBank",
    "WindQueryError",
    "WindGridError",
]
