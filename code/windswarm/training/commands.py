"""The ``windswarm train`` command (:mod:`windswarm.training.commands`)
=====================================================================

``windswarm train --config config/default.yaml --model full --seed 0 --out
checkpoints/full/seed0.pt`` trains one model with the ``train`` and ``swarm`` sections
of a profile on the training winds of ``<wind_dir>/index.csv``, writes the checkpoint,
its JSON sidecar and the training curve ``<results_dir>/train/{model}__seed{seed}.csv``.
Killed and started again with the same arguments, it resumes from its last periodic save.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from functools import cache
from pathlib import Path

from windswarm.config import ConfigError, config_digest, load_config, section


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="windswarm train", description=__doc__.split("\n\n", 1)[1])
    p.add_argument("--config", required=True, help="profile YAML, e.g. config/smoke.yaml")
    p.add_argument("--model", required=True, help="model name (windswarm.agents.MODELS)")
    p.add_argument("--seed", type=int, default=None, help="training seed (default: profile's)")
    p.add_argument("--out", required=True, help="checkpoint path, checkpoints/<model>/<name>.pt")
    p.add_argument("--curves", default=None, help="training-curve CSV (default: see above)")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: profile)")
    p.add_argument("--n", type=int, default=None, help="robots per team (swarm.n override)")
    p.add_argument("--k", type=int, default=None, help="neighbours (swarm.k override)")
    p.add_argument("--fresh", action="store_true", help="ignore and replace earlier saves")
    return p


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def train(argv: list[str]) -> int:
    """Entry point of ``windswarm train``; returns the exit code."""
    # waiting OpenMP threads sleep instead of spinning: with num_threads > 1 on shared
    # cores, spinning threads slow an update ten-fold (effective only before torch loads)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    args = _parser().parse_args(argv)
    from windswarm.agents.registry import get_spec
    from windswarm.swarm.config import SwarmConfig
    from windswarm.swarm.winds import load_wind_split
    from windswarm.training import checkpoint as ckpt
    from windswarm.training.sac import SACConfig, run_name
    from windswarm.training.sac import train as train_sac

    try:
        get_spec(args.model)
        config = load_config(args.config)
        cfg = section(config, "train", SACConfig)
        team = {"n": args.n, "k": args.k}
        swarm_cfg = section(config, "swarm", SwarmConfig)
        swarm_cfg = dataclasses.replace(swarm_cfg, **{k: v for k, v in team.items() if v})
    except (ConfigError, ValueError, TypeError) as exc:
        _log(f"windswarm train: {exc}")
        return 2
    overrides = {"seed": args.seed, "num_threads": args.threads}
    cfg = dataclasses.replace(cfg, **{k: v for k, v in overrides.items() if v is not None})

    out = Path(args.out)
    resume_files = [*ckpt.resume_paths(out), ckpt.sidecar_path(ckpt.resume_paths(out)[0])]
    if args.fresh:
        for path in (out, ckpt.sidecar_path(out), *resume_files):
            path.unlink(missing_ok=True)
    if out.exists():
        _log(f"windswarm train: {out} exists; nothing to do (--fresh to train again)")
        return 0

    # profile paths are relative to the working directory (the project root for Snakemake)
    wind_dir = Path(config["wind_dir"])
    results_dir = Path(config["results_dir"])
    curves = Path(args.curves or results_dir / "train" / f"{run_name(args.model, cfg.seed)}.csv")
    device = cfg.device if cfg.device == "cpu" or _cuda() else "cpu"

    @cache
    def winds(split: str):
        return load_wind_split(wind_dir, split, device=device)

    meta = {
        "profile": config,
        "profile_sha256": config_digest(config),
        "wind_index_sha256": ckpt.sha256_file(wind_dir / "index.csv"),
        "command": ["windswarm", "train", *argv],
    }
    _log(f"windswarm train: {run_name(args.model, cfg.seed)} -> {out}")
    try:
        train_sac(cfg, args.model, swarm_cfg, out, winds, curves, meta=meta, log=_log)
    except (ckpt.CheckpointError, FloatingPointError, ValueError, FileNotFoundError) as exc:
        _log(f"windswarm train: {exc}")
        return 1
    return 0


def _cuda() -> bool:
    import torch

    return torch.cuda.is_available()
