"""The simulator's layout conversions: exact copies, casts that round to nearest."""

from __future__ import annotations

import numpy as np
import pytest

from windswarm.swarm.layout import components_first, components_last


@pytest.mark.parametrize("shape", [(1, 1, 1), (2, 64, 25), (7, 3, 100)])
def test_conversions_are_transposes_and_inverse(shape):
    x = np.random.default_rng(sum(shape)).standard_normal(shape)
    last = components_last(x)
    assert last.flags.c_contiguous and np.array_equal(last, x.transpose(1, 2, 0))
    back = components_first(last)
    assert back.flags.c_contiguous and np.array_equal(back, x)


def test_a_cast_rounds_as_numpy_does():
    scales = 10.0 ** np.arange(-3, 2)[:, None, None]  # 1e-3 .. 10: every exponent range
    x = np.random.default_rng(1).standard_normal((5, 8, 25)) * scales
    got = components_last(x, np.float32)
    assert got.dtype == np.float32
    assert np.array_equal(got, x.transpose(1, 2, 0).astype(np.float32))
