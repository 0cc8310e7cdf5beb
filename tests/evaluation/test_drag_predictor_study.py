"""The drag-predictor study's paired statistics on hand-made scores with exact answers."""

from __future__ import annotations

import numpy as np
import pytest

from windswarm.studies.drag_predictor import paired_bootstrap


def test_a_constant_shift_in_every_field_is_the_difference_with_a_zero_width_interval():
    rng = np.random.default_rng(0)
    base = rng.uniform(0.001, 0.01, size=(1, 10))  # (seeds, fields), m
    shifted = np.repeat(base, 3, axis=0) - 0.0004  # 3 seeds, each 0.4 mm better everywhere
    point, low, high = paired_bootstrap(
        {"a": shifted, "b": base}, lambda m: m["a"] - m["b"], reps=500, seed=1
    )
    # paired over the fields: the field-to-field spread cancels exactly
    assert point == pytest.approx(-0.0004, abs=1e-15)
    assert low == pytest.approx(-0.0004, abs=1e-15) and high == pytest.approx(-0.0004, abs=1e-15)


def test_the_gap_share_and_an_interval_that_covers_zero_for_noise():
    observer = np.full((1, 8), 0.010)
    oracle = np.full((1, 8), 0.002)
    learned = np.full((2, 8), 0.004)  # closes (10 - 4) / (10 - 2) = 0.75 of the gap
    share = paired_bootstrap(
        {"observer": observer, "oracle": oracle, "x": learned},
        lambda m: (m["observer"] - m["x"]) / (m["observer"] - m["oracle"]),
        reps=200,
        seed=0,
    )
    assert share == pytest.approx((0.75, 0.75, 0.75))
    rng = np.random.default_rng(3)
    a, b = rng.normal(0, 1, (3, 10)), rng.normal(0, 1, (1, 10))
    point, low, high = paired_bootstrap({"a": a, "b": b}, lambda m: m["a"] - m["b"], 2000, 0)
    assert low < point < high and low < 0 < high  # same distribution: no difference
    with pytest.raises(ValueError, match="same fields"):
        paired_bootstrap({"a": a, "b": b[:, :5]}, lambda m: m["a"] - m["b"], 10, 0)
