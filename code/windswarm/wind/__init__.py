"""Turbulent wind fields (:mod:`windswarm.wind`)
==============================================

.. autosummary::

   generate   fluidsim ns2d runs -> CF netCDF files ``wind_{id:03d}.nc``
   dataset    open, index, checksum and verify the files
   sampler    periodic bilinear / linear-in-time sampling (NumPy and torch)
   commands   the ``windswarm generate-wind | index-wind | verify`` commands
"""

from windswarm.wind.sampler import WindBank, WindField


def open_field(path_or_id, data_dir=None):
    """Open one wind file lazily as an :class:`xarray.Dataset` (see :mod:`.dataset`)."""
    from windswarm.wind.dataset import open_field as _open

    return _open(path_or_id, data_dir=data_dir)


def split_ids(data_dir, split):
    """Ids of the fields of ``split`` ("train" or "test") in ``index.csv`` (see :mod:`.dataset`)."""
    from windswarm.wind.dataset import split_ids as _split_ids

    return _split_ids(data_dir, split)


__all__ = ["open_field", "split_ids", "WindField", "WindBank"]
