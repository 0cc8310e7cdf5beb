"""The ``windswarm evaluate`` command (:mod:`windswarm.evaluation.commands`)
=========================================================================

``windswarm evaluate --config config/default.yaml --method full --checkpoint
checkpoints/full/seed0.pt --out results/eval/full/seed0.nc`` runs the frozen protocol
(:mod:`windswarm.evaluation.protocol`) on a trained checkpoint; a classical controller
is named without a checkpoint (``--method observer --out results/eval/observer.nc``).
``--n`` and ``--k`` vary the team for the sensitivity experiments, ``--name`` sets the
name the tables and figures group the file under (default: the method).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from windswarm.config import ConfigError, load_config, section

# simulator settings an evaluation may set differently from the checkpoint's training
VARIED = ("n", "k", "episode_steps", "controller", "state_prev_compensation")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="windswarm evaluate", description=__doc__.split("\n\n")[1])
    p.add_argument("--config", required=True, help="profile YAML (evaluation and swarm sections)")
    p.add_argument("--method", required=True, help="classical controller or model name")
    p.add_argument("--checkpoint", type=Path, help="checkpoints/<model>/<name>.pt (learned only)")
    p.add_argument("--out", required=True, type=Path, help="netCDF file to write")
    p.add_argument("--name", help="name of the result in tables and figures (default: method)")
    p.add_argument("--n", type=int, help="robots per team (default: evaluation.n)")
    p.add_argument("--k", type=int, help="neighbours per robot (default: evaluation.k)")
    p.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's wind_dir)")
    p.add_argument(
        "--variables",
        nargs="+",
        help="recorded variables to keep (default all; position_error for the sensitivity runs)",
    )
    p.add_argument(
        "--allow-swarm-mismatch",
        action="store_true",
        help="evaluate even if the profile's swarm section differs from the checkpoint's",
    )
    return p


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _swarm_mismatch(trained: dict, evaluated: dict) -> list[str]:
    keys = sorted((set(trained) | set(evaluated)) - set(VARIED))
    # JSON round trip so that tuples and lists compare equal
    a, b = json.loads(json.dumps(trained)), json.loads(json.dumps(evaluated))
    return [
        f"swarm.{k}: trained {a.get(k)!r}, evaluated {b.get(k)!r}"
        for k in keys
        if a.get(k) != b.get(k)
    ]


def evaluate(argv: list[str]) -> int:
    """Entry point of ``windswarm evaluate``; returns the exit code."""
    args = _parser().parse_args(argv)
    import torch

    from windswarm.agents.registry import MODELS, get_spec
    from windswarm.evaluation import protocol
    from windswarm.evaluation.results import time_index
    from windswarm.swarm.config import SwarmConfig
    from windswarm.swarm.controllers import make_controller
    from windswarm.swarm.winds import load_wind_split
    from windswarm.training import checkpoint as ckpt

    try:
        config = load_config(args.config)
        cfg = section(config, "evaluation", protocol.EvalConfig)
        overrides = {"n": args.n, "k": args.k}
        cfg = dataclasses.replace(cfg, **{k: v for k, v in overrides.items() if v is not None})
        profile_swarm = section(config, "swarm", SwarmConfig)
    except (ConfigError, ValueError, TypeError) as exc:
        _log(f"windswarm evaluate: {exc}")
        return 2

    method, attrs = args.method, {"profile": str(config.get("profile", ""))}
    try:
        if method in protocol.CLASSICAL:
            if args.checkpoint is not None:
                raise ValueError(f"{method} is a classical controller: it takes no --checkpoint")
            swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg)
            controller = make_controller(dataclasses.replace(swarm_cfg, controller=method))
            train_seed = 0
        elif method in MODELS:
            if args.checkpoint is None:
                raise ValueError(f"model {method!r} needs --checkpoint")
            controller = ckpt.load_controller(args.checkpoint)
            if controller.name != method:
                raise ValueError(
                    f"{args.checkpoint} holds model {controller.name!r}, not {method!r}"
                )
            sidecar = json.loads(ckpt.sidecar_path(args.checkpoint).read_text())
            spec = get_spec(method)
            swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg, spec.prev_compensation)
            trained = sidecar.get("swarm", {})
            mismatch = _swarm_mismatch(trained, dataclasses.asdict(swarm_cfg))
            if mismatch and not args.allow_swarm_mismatch:
                raise ValueError(
                    f"{args.checkpoint} was trained with other simulator settings than the "
                    "profile's (--allow-swarm-mismatch to evaluate anyway):\n  "
                    + "\n  ".join(mismatch)
                )
            train_seed = int(sidecar.get("train", {}).get("seed", 0))
            attrs.update(
                checkpoint=str(args.checkpoint),
                checkpoint_sha256=ckpt.sha256_file(args.checkpoint),
                checkpoint_complete=int(bool(sidecar.get("complete", True))),
                global_step=int(sidecar.get("global_step", -1)),
                train_n=int(trained.get("n", -1)),
                train_k=int(trained.get("k", -1)),
                swarm_mismatch="; ".join(mismatch),
            )
        else:
            choices = ", ".join((*protocol.CLASSICAL, *MODELS))
            raise ValueError(f"unknown method {method!r}; choose one of {choices}")
    except (ValueError, OSError, ckpt.CheckpointError) as exc:
        _log(f"windswarm evaluate: {exc}")
        return 2

    variables = tuple(args.variables or protocol.RECORDED)
    if "position_error" not in variables or set(variables) - set(protocol.RECORDED):
        choices = ", ".join(protocol.RECORDED)
        _log(f"windswarm evaluate: --variables: position_error and any of {choices}")
        return 2
    device = cfg.device if cfg.device == "cpu" or torch.cuda.is_available() else "cpu"
    data_dir = args.data_dir or Path(config["wind_dir"])  # relative to the working dir
    if cfg.num_threads > 0:
        torch.set_num_threads(cfg.num_threads)
    winds = load_wind_split(data_dir, cfg.split, device=device)
    if hasattr(controller, "actor"):
        controller.actor.to(device)
    attrs.update(
        wind_index_sha256=ckpt.sha256_file(Path(data_dir) / "index.csv") or "",
        git_commit=ckpt.git_commit(),
    )
    ds = protocol.evaluate(
        controller, swarm_cfg, winds, cfg, method, train_seed, attrs, variables=variables
    )
    if args.name:
        ds.attrs["name"] = args.name
    protocol.write(ds, args.out)

    err = ds["position_error"].isel(method=0, seed=0).mean(("robot", "episode")).values  # (T,) m
    time = ds["time"].values
    marks = []
    for t in cfg.table_times:
        if t <= time[-1] + swarm_cfg.dt:
            marks.append(f"{t:g} s {err[time_index(time, t)]:.3f}")
    print(
        f"{ds.attrs['name']} (seed {train_seed}, n {swarm_cfg.n}, k {ds.attrs['k']}): mean "
        f"position error {err.mean():.4f} m over {cfg.episodes} episodes; " + ", ".join(marks)
    )
    print(f"wrote {args.out}")
    return 0
