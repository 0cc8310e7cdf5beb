"""Array layouts of the simulator (:mod:`windswarm.swarm.layout`)
==============================================================

The simulator keeps its arrays component first, (C, E, n), so that each NumPy operation
is one contiguous loop; the interface hands out (E, n, C). NumPy's strided copy between
the two costs more than the arithmetic of a step at these sizes, so the conversions are
compiled. A cast to a narrower float rounds to nearest, as NumPy's and torch's do.

.. autosummary::

   components_last    (C, E, n) -> (E, n, C)
   components_first   (E, n, C) -> (C, E, n)
"""

from __future__ import annotations

import numba
import numpy as np


def components_last(x: np.ndarray, dtype: type | None = None) -> np.ndarray:
    """A C-contiguous (E, n, C) copy of ``x`` (C, E, n), cast to ``dtype`` if given."""
    out = np.empty((*x.shape[1:], x.shape[0]), dtype=dtype or x.dtype)
    _last(x, out)
    return out


def components_first(x: np.ndarray, dtype: type | None = None) -> np.ndarray:
    """A C-contiguous (C, E, n) copy of ``x`` (E, n, C), cast to ``dtype`` if given."""
    out = np.empty((x.shape[-1], *x.shape[:-1]), dtype=dtype or x.dtype)
    _first(x, out)
    return out


@numba.njit(cache=True)
def _last(x, out):  # pragma: no cover (compiled)
    for c in range(x.shape[0]):
        for e in range(x.shape[1]):
            for i in range(x.shape[2]):
                out[e, i, c] = x[c, e, i]


@numba.njit(cache=True)
def _first(x, out):  # pragma: no cover
    for e in range(x.shape[0]):
        for i in range(x.shape[1]):
            for c in range(x.shape[2]):
                out[c, e, i] = x[e, i, c]
