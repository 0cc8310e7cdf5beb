"""The ``windswarm rollout`` command (:mod:`windswarm.swarm.commands`)
==================================================================

``windswarm rollout --config config/default.yaml --controller observer --noise code
--split test --episodes 20 --out results/rollout/observer.nc`` runs a controller for
``--episodes`` episodes (in one batch; episode ``i`` on field ``i mod F`` of the split)
and writes the record of :func:`windswarm.swarm.rollout`. The controller is a registered
name or the import path ``package.module:Class`` of your own
:class:`~windswarm.swarm.controllers.CompensationController`
(:func:`~windswarm.swarm.controllers.make_controller`).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import torch

from windswarm.cli import command_help
from windswarm.config import ConfigError, load_config, section
from windswarm.swarm.config import NOISE_PRESETS, SwarmConfig
from windswarm.swarm.controllers import CONTROLLERS, make_controller
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rollout import rollout as run_rollout
from windswarm.swarm.winds import SPLITS, load_wind_split


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(**command_help("rollout"))
    p.add_argument("--config", required=True, help="profile YAML (its swarm section is used)")
    p.add_argument("--out", required=True, type=Path, help="netCDF file to write")
    p.add_argument(
        "--controller",
        help=f"override swarm.controller: {', '.join(CONTROLLERS)}, or package.module:Class",
    )
    p.add_argument("--noise", choices=tuple(NOISE_PRESETS), help="override the sensor noise")
    p.add_argument("--split", choices=SPLITS, default="test", help="wind split (default test)")
    p.add_argument("--episodes", type=int, default=20, help="episodes (default 20)")
    p.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's wind_dir)")
    p.add_argument("--seed", type=int, help="override the profile's seed")
    return p


def rollout(argv: list[str]) -> int:
    """Entry point of ``windswarm rollout``; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        config = load_config(args.config)
        cfg = section(config, "swarm", SwarmConfig)
        if args.controller:
            cfg = dataclasses.replace(cfg, controller=args.controller)
        if args.noise:
            cfg = cfg.with_noise(args.noise)
        controller = make_controller(cfg)
    except (ConfigError, ValueError) as exc:
        print(f"windswarm rollout: {exc}", file=sys.stderr)
        return 2
    device = config.get("device", "cpu")
    if device == "cuda" and not torch.cuda.is_available():
        device = "cpu"
    seed = config.get("seed", 0) if args.seed is None else args.seed

    data_dir = args.data_dir or Path(config.get("wind_dir", "wind_data"))
    winds = load_wind_split(data_dir, args.split, device=device)
    env = SwarmEnv(cfg, winds, num_envs=args.episodes, seed=seed)
    fields = torch.arange(args.episodes) % winds.num_fields
    ds = run_rollout(env, controller, fields=fields)
    ds.attrs.update(profile=config.get("profile", ""), seed=seed, split=args.split)

    args.out.parent.mkdir(parents=True, exist_ok=True)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}
    ds.to_netcdf(args.out, engine="netcdf4", encoding=encoding)
    err = ds["position_error"].mean(("episode", "robot"))  # (time,) m
    times = range(0, round(float(err["time"][-1])) + 1, 10)
    marks = [f"{t} s {float(err.sel(time=t, method='nearest')):.3f}" for t in times]
    print(f"{controller.name}: mean position error {float(err.mean()):.4f} m; " + ", ".join(marks))
    print(f"wrote {args.out}")
    return 0
