"""``figures/wind_spectra.pdf``: kinetic energy spectra E(k) of the wind fields at a few times.

E(k) is the shell sum of the kinetic energy per unit mass of the Fourier modes with
``|k|`` in ``[k - dk / 2, k + dk / 2)``, divided by ``dk = 2 pi / L``, so that
``sum_k E(k) dk`` is the mean of ``(u**2 + v**2) / 2`` over the grid (m2 s-2; E in m3 s-2).
It is averaged over the given fields and over the frames within half a second of each
time shown. The k^-3 slope of the 2-D enstrophy cascade is drawn for reference, and the
slope fitted over the cascade range is printed and given in the legend.
"""

from __future__ import annotations

import argparse

import numpy as np

from windswarm.cli import command_help
from windswarm.plots import _style
from windswarm.wind.dataset import open_field
from windswarm.wind.spectral import energy_spectrum  # public: windswarm.wind.energy_spectrum

TIMES = (0.0, 20.0, 40.0, 60.0)  # s, episode time of the curves
FIT_RANGE = (4, 12)  # shells (units of 2 pi / L) of the fitted slope: forcing <= 2, grid 32


def fitted_slope(k: np.ndarray, energy: np.ndarray, length: float) -> float:
    """Least-squares slope of log E against log k over the shells :data:`FIT_RANGE`."""
    shells = np.rint(k / (2 * np.pi / length)).astype(int)
    sel = (shells >= FIT_RANGE[0]) & (shells <= FIT_RANGE[1])
    return float(np.polyfit(np.log(k[sel]), np.log(energy[sel]), 1)[0])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-wind-spectra"))
    parser.add_argument("--wind", nargs="+", required=True, help="wind_XXX.nc files")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)

    curves: dict[float, list[np.ndarray]] = {}
    for path in args.wind:
        with open_field(path) as ds:
            time = ds["time"].values
            length = float(ds.attrs["domain_length_x_m"])
            n = ds.sizes["x"]
            shown = [t for t in TIMES if t <= time[-1]]
            if len(shown) < 2:  # a short (smoke) window: its start and its end
                shown.append(float(time[-1]))
            for t in shown:
                frames = np.flatnonzero(np.abs(time - t) <= 0.5 + 1e-9)
                u = ds["u"].isel(time=frames).values.astype(np.float64)
                v = ds["v"].isel(time=frames).values.astype(np.float64)
                k, energy = energy_spectrum(u, v, length)
                curves.setdefault(t, []).append(energy.mean(0))

    fig, ax = _style.figure(aspect=0.75)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    slopes = {}
    for color, (t, per_field) in zip(colors, sorted(curves.items()), strict=False):
        mean = np.mean(per_field, axis=0)
        slopes[t] = fitted_slope(k, mean, length)
        ax.loglog(k[1:-1], mean[1:-1], color=color,  # the last shell is incomplete
                  label=f"t = {t:.0f} s (fitted slope {slopes[t]:.2f})")  # fmt: skip
    # k^-3 through the last curve at the start of the fitted range
    dk = 2 * np.pi / length
    k_ref = np.array([FIT_RANGE[0], 3 * FIT_RANGE[1]]) * dk
    anchor = np.mean(curves[max(curves)], axis=0)[FIT_RANGE[0]]
    ax.loglog(k_ref, 3 * anchor * (k_ref / k_ref[0]) ** -3.0, "k--", lw=0.8,
              label=r"$k^{-3}$ (enstrophy cascade)")  # fmt: skip
    ax.axvspan(k[1] * 0.8, 2 * dk, color="0.85", lw=0, zorder=0)
    ax.text(1.4 * dk, ax.get_ylim()[0] * 3, "forced\nband", fontsize=6, ha="center")
    ax.set_xlabel(r"wavenumber $k$ (rad m$^{-1}$)")
    ax.set_ylabel(r"$E(k)$ (m$^3$ s$^{-2}$)")
    ax.set_title(f"{len(args.wind)} field(s), {n}$^2$ stored grid, L = {length:g} m")
    ax.legend(loc="lower left", bbox_to_anchor=(0.27, 0.0))
    _style.save(fig, args.out)
    shown = ", ".join(f"{t:.0f} s: {s:.2f}" for t, s in slopes.items())
    print(f"{args.out}: E(k) slope over k = {FIT_RANGE[0]}-{FIT_RANGE[1]} x 2pi/L: {shown}")
    return 0
