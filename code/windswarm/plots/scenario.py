"""``figures/scenario.pdf``: the paper's Fig. 1, 36 robots holding a 6 x 6 square formation
with trajectory tracking only, at four instants; blue arrows show the wind, the red dot
the target of the bottom-left robot."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import torch

from windswarm.cli import command_help
from windswarm.config import load_config, section
from windswarm.plots import _style
from windswarm.swarm import SwarmConfig, SwarmEnv, TrackingOnly, rollout
from windswarm.wind.sampler import WindBank


def draw(cfg: SwarmConfig, winds: WindBank, seed: int, arrows: int = 16):
    """Run one tracking-only episode of ``cfg`` in field 0 of ``winds``; return the figure."""
    env = SwarmEnv(cfg, winds, num_envs=1, seed=seed)
    ds = rollout(env, TrackingOnly(), fields=torch.zeros(1, dtype=torch.long)).isel(episode=0)
    picks = np.linspace(0, ds.sizes["time"] - 1, 4).round().astype(int)
    grid = (np.arange(arrows) + 0.5) * winds.lx / arrows
    gx, gy = np.meshgrid(grid, grid)
    xy = torch.as_tensor(np.stack([gx.ravel(), gy.ravel()], -1))[None]

    fig, axes = _style.figure(_style.TEXT_WIDTH, 0.27, ncols=4, sharey=True)
    for ax, k in zip(axes, picks, strict=True):
        t = float(ds["time"][k])
        w = winds.sample(torch.zeros(1, dtype=torch.long), t, xy)[0].numpy()
        u, v = w[:, 0].reshape(gx.shape), w[:, 1].reshape(gx.shape)
        ax.quiver(gx, gy, u, v, color="tab:blue", alpha=0.7, width=0.005)
        r = ds["position"].isel(time=k).values  # (robot, axis)
        ax.scatter(r[:, 0], r[:, 1], s=6, color="k", zorder=3)
        target = ds["target_position"].isel(time=k, robot=0).values
        ax.scatter(*target, s=10, color="red", zorder=4)
        ax.set_title(f"t = {t:.0f} s")
        ax.set(xlim=(0, winds.lx), ylim=(0, winds.ly), xlabel="x (m)", aspect="equal")
        ax.grid(False)
    axes[0].set_ylabel("y (m)")
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-scenario"))
    parser.add_argument("--wind", required=True, help="a wind_XXX.nc file")
    parser.add_argument("--out", required=True, help="PDF to write")
    parser.add_argument("--config", required=True, help="profile YAML (its swarm section)")
    args = parser.parse_args(argv)

    config = load_config(args.config)
    cfg = dataclasses.replace(section(config, "swarm", SwarmConfig), n=36, target="station")
    winds = WindBank.from_files([args.wind])
    _style.save(draw(cfg, winds, seed=config["seed"]), args.out)
    return 0
