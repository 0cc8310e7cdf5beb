"""Mean against sum aggregation of the full GCNN, decided on the validation fields.

    # train one model per aggregation and seed (one process each; run two at once)
    python code/benchmarks/aggregation_validation.py train --aggregation sum --seed 0 \\
        --work /tmp/agg
    # evaluate them, and optionally shipped checkpoints, on the validation fields; report
    python code/benchmarks/aggregation_validation.py report --work /tmp/agg \\
        --shipped checkpoints/full/seed0.pt checkpoints/full/seed1.pt checkpoints/full/seed2.pt

The validation fields are ``--val-fields`` (5) of the recorded train fields, drawn from the
profile's seed (:func:`windswarm.swarm.winds.validation_ids`); they are never trained on. The
models train with the default ``train`` section (budget, batch, seeds) and differ only in
``train.aggregation``. ``--pool`` limits the training fields to those present (a partial
regeneration of ``wind_data/``); the pool is printed and recorded in each sidecar, and both
aggregations train on the same pool. Every model is then evaluated under the frozen
protocol's settings on the validation split: ``evaluation.episodes`` episodes spread over
the validation fields, the field as the CI unit, the mean as the estimator. The report
prints each model's validation error with its 95 % CI (Student t over the fields for one
seed, the seed x field bootstrap for several) and the paired difference sum - mean per field.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from windswarm.config import load_config, section
from windswarm.evaluation import bootstrap, metrics, protocol
from windswarm.swarm import SwarmConfig
from windswarm.swarm.winds import split_field_ids
from windswarm.training.checkpoint import load_controller
from windswarm.training.sac import SACConfig, train
from windswarm.wind import WindBank
from windswarm.wind.dataset import field_path


def _setup(config_path: str, val_fields: int):
    config = load_config(config_path)
    # the default profile pins val_fields: 0 for its shipped checkpoints; the study holds
    # out the schema default's 5 validation fields (never trained on)
    sac = replace(section(config, "train", SACConfig), val_fields=val_fields)
    data_dir = Path(config["wind_dir"])
    seed = int(config["seed"])
    val_ids = split_field_ids(data_dir, "val", sac.val_fields, seed)
    train_ids = split_field_ids(data_dir, "train", sac.val_fields, seed)
    return config, sac, data_dir, val_ids, train_ids


def cmd_train(args) -> None:
    config, sac, data_dir, val_ids, train_ids = _setup(args.config, args.val_fields)
    if args.pool:
        train_ids = [i for i in train_ids if field_path(i, data_dir).is_file()]
    print(f"validation fields {val_ids}; training on {len(train_ids)} fields {train_ids}")
    banks = {
        "train": WindBank.from_files([field_path(i, data_dir) for i in train_ids]),
        "val": WindBank.from_files([field_path(i, data_dir) for i in val_ids]),
    }
    cfg = replace(sac, aggregation=args.aggregation, seed=args.seed, eval_split="val")
    name = f"full_{args.aggregation}"
    out = Path(args.work) / name / f"seed{args.seed}.pt"
    swarm = section(config, "swarm", SwarmConfig)
    meta = {"train_field_ids": train_ids, "val_field_ids": val_ids, "profile": config}
    started = time.perf_counter()
    train(cfg, "full", swarm, out, banks.__getitem__, out.with_suffix(".curves.csv"), meta=meta)
    print(f"{name} seed {args.seed}: {time.perf_counter() - started:.0f} s -> {out}")


def _field_scores(path: Path, config, eval_cfg, val_bank) -> tuple[np.ndarray, np.ndarray]:
    """Episode-mean errors (m) of one checkpoint on the validation episodes, and their fields."""
    cache = path.with_suffix(".val.nc") if path.is_relative_to(Path("/tmp")) else None
    controller = load_controller(path)
    swarm = protocol.protocol_swarm(section(config, "swarm", SwarmConfig), eval_cfg)
    ds = protocol.evaluate(controller, swarm, val_bank, eval_cfg, "full")
    if cache is not None:
        protocol.write(ds, cache)
    err = ds["position_error"].isel(method=0, seed=0).mean(("robot", "time")).values
    return err, ds["field_id"].values


def cmd_report(args) -> None:
    config, sac, data_dir, val_ids, _ = _setup(args.config, args.val_fields)
    eval_cfg = section(config, "evaluation", protocol.EvalConfig)
    eval_cfg = replace(eval_cfg, split="val", batch_envs=eval_cfg.episodes)
    val_bank = WindBank.from_files([field_path(i, data_dir) for i in val_ids])
    torch.set_num_threads(1)
    groups: dict[str, list[Path]] = {}
    for path in sorted(Path(args.work).glob("full_*/seed*.pt")):
        groups.setdefault(path.parent.name, []).append(path)
    for path in args.shipped or []:
        groups.setdefault("shipped_mean_all50", []).append(Path(path))
    print(f"validation fields {val_ids}: {eval_cfg.episodes} episodes, field-level CIs")
    per_field: dict[str, np.ndarray] = {}
    print("| model | seeds | validation error (m) | 95 % CI | per seed |")
    print("|---|---|---|---|---|")
    for name, paths in groups.items():
        scores, fields = [], None
        for path in paths:
            err, fields = _field_scores(path, config, eval_cfg, val_bank)
            scores.append(err)
        x = np.array(scores)  # (S, E)
        # the field is the CI unit; a one-field split (smoke) can only give episode CIs
        clusters = fields if len(set(fields)) > 1 else None
        est = bootstrap.interval_estimates(
            {name: x}, "mean", eval_cfg.bootstrap_reps, eval_cfg.seed, clusters=clusters
        )[name]
        per_field[name] = metrics.cluster_means(x, fields).mean(axis=0)  # (F,)
        seeds = ", ".join(f"{s:.4f}" for s in x.mean(axis=1))
        print(
            f"| {name} | {len(paths)} | {float(est.point):.4f} | "
            f"[{float(est.low):.4f}, {float(est.high):.4f}] | {seeds} |"
        )
    if "full_sum" in per_field and "full_mean" in per_field and len(val_ids) > 1:
        d = per_field["full_sum"] - per_field["full_mean"]  # (F,) m, paired by field
        mean, low, high = metrics.t_interval(d[None, :, None], eval_cfg.confidence)
        print(
            f"sum - mean, paired over the {d.size} validation fields: {float(mean[0]):+.4f} m "
            f"[{float(low[0]):+.4f}, {float(high[0]):+.4f}]; per field {np.round(d, 4).tolist()}"
        )
    for name, paths in groups.items():
        side = paths[0].with_suffix(".json")
        if side.is_file():
            meta = json.loads(side.read_text())
            print(f"{name}: updates {meta.get('updates')}, {meta.get('wall_time_s')} s")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("mode", choices=("train", "report"))
    p.add_argument("--config", default="config/default.yaml")
    p.add_argument("--work", default="/tmp/agg", help="folder of the trained models")
    p.add_argument("--aggregation", choices=("mean", "sum"), default="sum")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--val-fields", type=int, default=5, help="validation fields, count")
    p.add_argument("--pool", action="store_true", help="train on the train fields present")
    p.add_argument("--shipped", nargs="*", help="shipped checkpoints to evaluate beside")
    args = p.parse_args()
    torch.set_num_threads(1)
    cmd_train(args) if args.mode == "train" else cmd_report(args)


if __name__ == "__main__":
    main()
