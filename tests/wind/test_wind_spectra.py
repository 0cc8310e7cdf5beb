"""Energy spectra of the wind fields: Parseval, shells, and the figure from real files."""

from __future__ import annotations

import numpy as np
import pytest

from windswarm.plots.wind_spectra import energy_spectrum, fitted_slope, main
from windswarm.wind.dataset import field_path

L, N = 10.0, 32


def test_spectrum_sums_to_the_mean_kinetic_energy():
    rng = np.random.default_rng(0)
    u, v = rng.standard_normal((2, 3, N, N))
    k, energy = energy_spectrum(u, v, L)
    assert energy.shape == (3, N // 2 + 1) and k[1] == pytest.approx(2 * np.pi / L)
    np.testing.assert_allclose(energy.sum(-1) * k[1], 0.5 * (u**2 + v**2).mean((-2, -1)))


def test_a_single_mode_lands_in_its_shell():
    x = np.arange(N) * L / N
    X, Y = np.meshgrid(x, x)
    k0 = 2 * np.pi / L
    u = 2.0 * np.cos(3 * k0 * X)  # shell 3, energy u**2 / 2 averaged = 1 m2 s-2
    v = np.zeros_like(u)
    k, energy = energy_spectrum(u, v, L)
    assert energy[3] * k0 == pytest.approx(1.0)
    assert np.abs(np.delete(energy, 3)).max() < 1e-12


def test_a_power_law_spectrum_gives_its_slope():
    k = np.arange(N // 2 + 1) * 2 * np.pi / L
    energy = np.zeros_like(k)
    energy[1:] = k[1:] ** -3.0
    assert fitted_slope(k, energy, L) == pytest.approx(-3.0)


def test_figure_from_real_fields(small_wind_dir, tmp_path, capsys):
    out = tmp_path / "wind_spectra.pdf"
    files = [str(field_path(i, small_wind_dir)) for i in range(3)]
    assert main(["--wind", *files, "--out", str(out)]) == 0
    assert out.stat().st_size > 0 and out.with_suffix(".png").stat().st_size > 0
    printed = capsys.readouterr().out
    slopes = [float(s.split(": ")[-1]) for s in printed.split("2pi/L: ")[1].split(", ")]
    # 32^2 simulated: the fit range reaches the dealiased shells, so only "decaying" is checked
    assert len(slopes) == 2 and all(s < -1 for s in slopes)
