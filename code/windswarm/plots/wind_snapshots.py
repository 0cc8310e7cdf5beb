"""``figures/wind_snapshots.pdf``: vorticity and wind arrows of one field at four times."""

from __future__ import annotations

import argparse

import numpy as np

from windswarm.cli import command_help
from windswarm.plots import _style
from windswarm.wind.dataset import open_field


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-wind-snapshots"))
    parser.add_argument("--wind", required=True, help="a wind_XXX.nc file")
    parser.add_argument("--out", required=True)
    parser.add_argument("--arrows", type=int, default=16, help="arrows per side")
    args = parser.parse_args(argv)

    with open_field(args.wind) as ds:
        time = ds["time"].values
        picks = np.linspace(0, time[time <= time[-1] - 0.25].size - 1, 4).round().astype(int)
        x, y = ds["x"].values, ds["y"].values
        frames = [ds.isel(time=int(k)).load() for k in picks]
        field_id = ds.attrs["field_id"]

    vmax = max(float(np.abs(f["vorticity"]).max()) for f in frames)
    fig, axes = _style.figure(_style.TEXT_WIDTH, 0.27, ncols=4, sharey=True)
    step = max(1, len(x) // args.arrows)
    for ax, frame in zip(axes, frames, strict=True):
        mesh = ax.pcolormesh(x, y, frame["vorticity"], cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                             shading="nearest", rasterized=True)  # fmt: skip
        s = (slice(None, None, step), slice(None, None, step))
        ax.quiver(x[s[1]], y[s[0]], frame["u"].values[s], frame["v"].values[s],
                  color="k", scale=15 * 12, width=0.006)  # fmt: skip
        speed = float(np.hypot(frame["u"], frame["v"]).max())
        ax.set_title(f"t = {float(frame['time']):.0f} s\nmax |w| = {speed:.1f} m/s")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.grid(False)
    axes[0].set_ylabel("y (m)")
    fig.colorbar(mesh, ax=axes, label=r"vorticity (s$^{-1}$)", shrink=0.9, pad=0.01)
    fig.suptitle(f"wind field {field_id:03d}", y=1.08)
    _style.save(fig, args.out)
    return 0
