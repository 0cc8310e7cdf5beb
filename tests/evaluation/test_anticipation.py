"""The lagged drag correlation on fields whose answer is known exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from windswarm.evaluation.anticipation import (
    AnticipationConfig,
    anticipation,
    lagged_correlation,
    summarize,
)
from windswarm.wind import WindBank

L, GRID, U0, AMPLITUDE = 10.0, 128, 2.0, 0.5  # m, nodes, m/s, m/s
FRAME_DT, FRAMES = 1.0 / 15.0, 931  # s: frames on the control steps, 62 s


def advected_sine_bank() -> WindBank:
    """u = U0 + A sin(2 pi (x - U0 t) / L), v = 0: one wave, uniformly advected along x."""
    x = torch.arange(GRID, dtype=torch.float64) * (L / GRID)
    t = torch.arange(FRAMES, dtype=torch.float64)[:, None] * FRAME_DT
    data = torch.zeros(1, FRAMES, 3, GRID, GRID, dtype=torch.float64)
    u = U0 + AMPLITUDE * torch.sin(2 * math.pi * (x[None, :] - U0 * t) / L)  # (T, nx)
    data[0, :, 0] = u[:, None, :]
    return WindBank(data, 0.0, FRAME_DT, L, L, dtype=torch.float64)


def test_lagged_correlation_peaks_at_the_shift_of_a_delayed_copy():
    rng = np.random.default_rng(0)
    signal = rng.standard_normal((400, 2))
    shift = 7
    # lead[t] = signal[t + shift], follow[t] = signal[t]: lead is ahead by shift samples,
    # so corr(lead[t - tau], follow[t]) is 1 at tau = shift
    lead, follow = signal[shift:], signal[:-shift]
    rho = lagged_correlation(lead, follow, 10)
    assert rho.shape == (21,)
    assert int(np.argmax(rho)) - 10 == shift
    assert rho[10 + shift] == pytest.approx(1.0, abs=1e-12)
    assert abs(rho[10]) < 0.2  # white noise: no correlation at lag 0


def test_lagged_correlation_refuses_mismatched_series_and_too_long_lags():
    with pytest.raises(ValueError, match="one shape"):
        lagged_correlation(np.zeros((10, 2)), np.zeros((11, 2)), 3)
    with pytest.raises(ValueError, match="max_lag = 9"):
        lagged_correlation(np.ones((10, 1)), np.ones((10, 1)), 9)


def test_upwind_neighbour_leads_by_separation_over_mean_wind_in_an_advected_sine():
    cfg = AnticipationConfig(anchors=3, separations=(0.8, 1.6), max_lag=30, duration=60.0)
    pairs, peaks = anticipation(advected_sine_bank(), cfg)
    upwind = peaks[(peaks.direction == "along") & (peaks.separation_m > 0)]
    # s / U0 = 0.4 s and 0.8 s: 6 and 12 control steps, exactly
    expected = upwind.separation_m / U0
    np.testing.assert_allclose(upwind.lag_peak_s, expected, atol=1e-9)
    np.testing.assert_allclose(upwind.advection_s, expected, rtol=0.01)
    assert (upwind.corr_peak > 0.999).all()
    downwind = peaks[(peaks.direction == "along") & (peaks.separation_m < 0)]
    np.testing.assert_allclose(downwind.lag_peak_s, downwind.separation_m / U0, atol=1e-9)
    # across the wind the wave is the same at every instant: peak at lag 0, correlation 1
    across = peaks[peaks.direction == "across"]
    np.testing.assert_allclose(across.lag_peak_s, 0.0, atol=1e-12)
    assert (across.corr_lag0 > 0.999).all()
    # the anchor's own drag and its mean speed
    own = peaks[peaks.direction == "self"]
    assert (own.corr_lag0 > 0.999999).all()
    np.testing.assert_allclose(own.mean_speed_m_s, U0, rtol=0.01)

    table = summarize(pairs)
    assert set(table.direction) == {"self", "along", "across"}
    row = table[(table.direction == "along") & (table.separation_m == 0.8) & (table.lag_steps == 6)]
    assert float(row.corr_drag.iloc[0]) > 0.999
    assert int(row.pairs.iloc[0]) == 3
