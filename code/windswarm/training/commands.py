"""The ``windswarm train`` command (:mod:`windswarm.training.commands`)
=====================================================================

``windswarm train --config config/default.yaml --model full --seed 0 --out
checkpoints/full/seed0.pt`` trains one model with the ``train`` and ``swarm`` sections
of a profile on the training winds of ``<wind_dir>/index.csv``, writes the checkpoint,
its JSON sidecar and the training curve ``<results_dir>/train/{model}__seed{seed}.csv``.
Killed or interrupted (Ctrl-C: exit code 130) and started again with the same arguments,
it resumes from its last periodic save, curves included. A checkpoint that is already
there is checked (bytes against its sidecar, finite weights, the settings it was trained
with against the profile's ``train`` and ``swarm`` sections and the arguments) and kept
if it passes; otherwise the command stops naming what differs (``--fresh`` retrains).
One run per ``--out``: a second run to the same path stops at once, naming the pid of the
first (:func:`~windswarm.training.checkpoint.output_lock`).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from functools import cache
from pathlib import Path

from windswarm.cli import command_help
from windswarm.config import ConfigError, config_digest, load_config, section


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(**command_help("train"))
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
    from windswarm.training import checkpoint as ckpt
    from windswarm.training.sac import SACConfig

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
    try:
        with ckpt.output_lock(out):  # one writer per output: a second run stops here
            return _train_locked(args, argv, config, cfg, swarm_cfg, out)
    except ckpt.OutputBusyError as exc:
        _log(f"windswarm train: {exc}")
        return 1


def _train_locked(args, argv, config, cfg, swarm_cfg, out: Path) -> int:
    """The rest of ``windswarm train``, run while this process holds the lock of ``out``."""
    from windswarm.agents.registry import get_spec
    from windswarm.swarm.winds import load_wind_split
    from windswarm.training import checkpoint as ckpt
    from windswarm.training.sac import run_name
    from windswarm.training.sac import train as train_sac

    resume_files = [*ckpt.resume_paths(out), ckpt.sidecar_path(ckpt.resume_paths(out)[0])]
    if args.fresh:
        for path in (out, ckpt.sidecar_path(out), *resume_files):
            path.unlink(missing_ok=True)
    if out.exists():
        # a checkpoint that is there must still be the one this command would train
        spec_swarm = dataclasses.replace(
            swarm_cfg, state_prev_compensation=get_spec(args.model).prev_compensation
        )
        try:
            problems = _stale(out, dataclasses.asdict(cfg), dataclasses.asdict(spec_swarm))
        except ckpt.CheckpointError as exc:
            _log(f"windswarm train: {exc}\n(--fresh to train it again)")
            return 1
        if problems:
            _log(
                f"windswarm train: {out} was trained with other settings than the profile's "
                "and the arguments (--fresh to train it again):\n  " + "\n  ".join(problems)
            )
            return 1
        _log(f"windswarm train: {out} exists; nothing to do (--fresh to train again)")
        return 0

    # profile paths are relative to the working directory (the project root for Snakemake)
    wind_dir = Path(config["wind_dir"])
    results_dir = Path(config["results_dir"])
    curves = Path(args.curves or results_dir / "train" / f"{run_name(args.model, cfg.seed)}.csv")
    device = cfg.device if cfg.device == "cpu" or _cuda() else "cpu"

    @cache
    def winds(split: str):
        # "train" excludes the validation fields (train.val_fields, drawn from the root seed)
        return load_wind_split(wind_dir, split, device, cfg.val_fields, int(config["seed"]))

    meta = {
        "profile": config,
        "profile_sha256": config_digest(config),
        "wind_index_sha256": ckpt.sha256_file(wind_dir / "index.csv"),
        "command": ["windswarm", "train", *argv],
    }
    _log(f"windswarm train: {run_name(args.model, cfg.seed)} -> {out}")
    try:
        train_sac(cfg, args.model, swarm_cfg, out, winds, curves, meta=meta, log=_log)
    except (ckpt.CheckpointError, FloatingPointError, ValueError, OSError) as exc:
        _log(f"windswarm train: {exc}")
        return 1
    except KeyboardInterrupt:
        resume = ckpt.resume_paths(out)[0]
        kept = (
            f"its last periodic save {resume} is kept: run the same command again to resume"
            if resume.exists()
            else "no periodic save was made yet"
        )
        _log(f"windswarm train: interrupted before {out} was written; {kept}")
        return 130
    return 0


def _stale(out: Path, train: dict, swarm: dict) -> list[str]:
    """Settings under which ``out`` was trained that differ from this command's.

    Loads ``out`` with every check of :func:`~windswarm.training.checkpoint.load_checkpoint`
    (bytes against the sidecar, finiteness), then compares the sidecar's ``train``
    (:func:`~windswarm.training.checkpoint.train_mismatch`, seed included) and ``swarm``.
    """
    import json

    from windswarm.training import checkpoint as ckpt

    ckpt.load_checkpoint(out)
    sidecar = json.loads(ckpt.sidecar_path(out).read_text())
    problems = ckpt.train_mismatch(sidecar.get("train", {}), train)
    a = {**ckpt.SWARM_RECORDED_BEFORE, **json.loads(json.dumps(sidecar.get("swarm", {})))}
    b = json.loads(json.dumps(swarm))
    problems += [
        f"swarm.{k}: trained {a.get(k)!r}, now {b.get(k)!r}"
        for k in sorted(set(a) | set(b))
        if a.get(k) != b.get(k)
    ]
    return problems


def _cuda() -> bool:
    import torch

    return torch.cuda.is_available()
