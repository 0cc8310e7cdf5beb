"""Supervised training of the drag predictor (:mod:`windswarm.training.drag_predictor`)
=====================================================================================

Read top to bottom: the config, the rollouts that make the data, then one loop. The
network (:mod:`windswarm.agents.drag_predictor`) learns the simulator's true drag of the
coming step (``env.drag``, privileged: a training label only) from what a robot has: its
window of one-step observer estimates, its measured velocity and its neighbours'.

- **Data.** Rollouts with the extrapolating observer as the behaviour controller (an
  untrained predictor is exactly that law), ``train_episodes`` on the *train* fields
  and ``val_episodes`` on the *validation* fields (``train.val_fields`` of the profile);
  the test fields are never touched. The episodes of a split run in its fields in turn
  (episode ``i`` in field ``i mod F``). The data are seeded by ``data_seed``, written once
  to ``data`` and shared by every training seed and both variants (the seeds vary the
  initialisation and the minibatches).
- **Loss.** Mean squared error of the correction to the extrapolation, in units of the
  training data's residual standard deviation; Adam.
- **Choice.** After every epoch the RMSE on the validation data; the epoch with the
  lowest is kept (validation only, never the test fields).
- **Save.** ``checkpoints/<name>/seed<seed>.pt`` with its sidecar, through
  :func:`windswarm.training.checkpoint.save_checkpoint`.

::

    python -m windswarm.training.drag_predictor --seed 0            # cooperative
    python -m windswarm.training.drag_predictor --seed 0 --no-neighbours   # ablation

.. autosummary::

   Args                  the settings, one typed field each
   collect               rollouts -> (history, velocity, graph, drag) arrays
   load_drag_predictor   ``--factory`` of ``windswarm evaluate``: checkpoint -> controller
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import torch

from windswarm.agents.drag_predictor import (
    DragPredictor,
    DragPredictorController,
    PredictorArch,
    edge_features,
    own_features,
)
from windswarm.config import PROJECT_ROOT, load_config, section
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.winds import split_field_ids
from windswarm.training import checkpoint as ckpt
from windswarm.wind import WindBank
from windswarm.wind.dataset import field_path

DATA_WINDOW = 6  # estimates kept per robot in the data: any window up to this one


@dataclass
class Args:
    """Settings of one training run of the drag predictor."""

    config: str = "config/default.yaml"
    """Profile: its swarm section (simulator, sensor noise), wind_dir, seed, train.val_fields."""
    seed: int = 0
    """Training seed: network initialisation and minibatch order."""
    neighbours: bool = True
    """Use the neighbours' messages; False trains the ablation (own history only)."""
    out: str = ""
    """Checkpoint path; empty: checkpoints/<name>/seed<seed>.pt."""
    num_threads: int = 1
    """Torch intra-op threads, count."""

    # Data
    data: str = "results/drag_predictor/data.pt"
    """Cache of the rollouts (made on first use, shared by seeds and variants)."""
    data_seed: int = 0
    """Seed of the rollouts (formation starts, fields, sensor noise)."""
    train_episodes: int = 32
    """Episodes of 60 s on the train fields, count."""
    val_episodes: int = 10
    """Episodes on the validation fields, count (2 per field of the default profile)."""
    num_envs: int = 8
    """Episodes simulated together, count."""
    train_fields: int = 12
    """Train fields the episodes run in (the first of the train split by id), count; 0: all."""
    behaviour_gain: float = 1.0
    """g of the extrapolating observer that collects the data, dimensionless."""
    skip_steps: int = 15
    """First steps of each episode left out (the window fills; the start transient)."""

    # Algorithm specific arguments
    window: int = 4
    """W, one-step estimates per robot the network sees, count (<= 6)."""
    hidden: int = 32
    """Width of the hidden layers, count."""
    base_gain: float = 1.0
    """g of the extrapolation the network corrects, dimensionless."""
    epochs: int = 6
    """Passes over the training data, count."""
    batch_size: int = 64
    """Team graphs per gradient step, count."""
    learning_rate: float = 2e-3
    """Adam step size."""
    stride: int = 2
    """Use every stride-th step of the training data per epoch (consecutive steps are
    nearly the same sample), count; the offset turns every epoch."""


def _swarm(config: dict) -> SwarmConfig:
    return section(config, "swarm", SwarmConfig)


@torch.no_grad()
def collect(
    cfg: SwarmConfig, winds, episodes: int, num_envs: int, seed: int, gain: float, skip: int
) -> dict[str, torch.Tensor]:
    """Roll out the extrapolating observer and record inputs and labels.

    Parameters
    ----------
    cfg : SwarmConfig
    winds : WindBank
    episodes, num_envs : int
        Episodes in all, and simulated together.
    seed : int
        Root seed of the simulator streams (environment ``i`` of the run has id ``i``).
    gain : float
        g of the behaviour law ``f_c = -clip(f_hat + g (f_hat - f_hat_prev))``.
    skip : int
        First steps of every episode not recorded.

    Returns
    -------
    dict of Tensor
        ``history`` (N, n, 6, 2) N, ``velocity`` (N, n, 2) m/s, ``neighbors`` (N, n, k)
        int16, ``rel_pos`` (N, n, k, 2) m, ``drag`` (N, n, 2) N: one row per team and step.
    """
    behaviour = DragPredictorController(DragPredictor(PredictorArch(DATA_WINDOW, 8, False, gain)))
    out: dict[str, list[torch.Tensor]] = {k: [] for k in ("history", "velocity", "neighbors")}
    out.update(rel_pos=[], drag=[])
    for start in range(0, episodes, num_envs):
        size = min(num_envs, episodes - start)
        env = SwarmEnv(cfg, winds, size, seed, first_env=start)
        fields = torch.arange(start, start + size) % winds.num_fields
        obs = env.reset(fields)
        behaviour.reset(env)
        for step in range(cfg.episode_steps):
            force = behaviour(obs)  # updates the window with this observation's estimate
            if step >= skip:
                out["history"].append(behaviour.memory.history.clone())
                out["velocity"].append(obs.features[..., 4:6].clone())
                out["neighbors"].append(obs.neighbors.to(torch.int16))
                out["rel_pos"].append(obs.rel_pos.float())
                out["drag"].append(env.drag.float())  # the label: the drag of the coming step
            obs, _, _, _ = env.step(force)
    return {k: torch.cat(v) for k, v in out.items()}


def make_data(
    args: Args, config: dict, winds: Mapping[str, WindBank] | None = None
) -> dict[str, dict[str, torch.Tensor]]:
    """The train and validation rollouts, from ``args.data`` or made and cached there.

    ``winds`` (``{"train": bank, "val": bank}``) replaces the profile's wind files (tests).
    """
    path = Path(args.data)
    cfg = _swarm(config)
    key = dict(
        swarm=asdict(cfg),
        train_episodes=args.train_episodes,
        val_episodes=args.val_episodes,
        num_envs=args.num_envs,
        data_seed=args.data_seed,
        behaviour_gain=args.behaviour_gain,
        skip_steps=args.skip_steps,
        train_fields=args.train_fields,
        val_fields=int(config.get("train", {}).get("val_fields", 5)),
        wind_index_sha256=ckpt.sha256_file(Path(config["wind_dir"]) / "index.csv"),
    )
    if winds is not None:
        key["banks"] = {split: list(map(int, bank.ids)) for split, bank in winds.items()}
    key = json.loads(json.dumps(key))
    if path.is_file():
        data = torch.load(path, weights_only=True)
        if data.get("key") == key:
            return data
        print(f"{path}: made under other settings; collecting again", file=sys.stderr)
    seed, val_fields = int(config.get("seed", 0)), key["val_fields"]
    data = {"key": key}
    for split, episodes in (("train", args.train_episodes), ("val", args.val_episodes)):
        if winds is not None:
            bank = winds[split]
        else:
            ids = split_field_ids(config["wind_dir"], split, val_fields, seed)
            if split == "train" and args.train_fields > 0:
                ids = ids[: args.train_fields]
            bank = WindBank.from_files([field_path(i, config["wind_dir"]) for i in ids])
        t0 = time.time()
        data[split] = collect(
            cfg,
            bank,
            episodes,
            args.num_envs,
            args.data_seed + (split == "val") * 10_000,
            args.behaviour_gain,
            args.skip_steps,
        )
        data[split]["field_ids"] = torch.tensor(bank.ids)
        print(f"collected {episodes} {split} episodes in {time.time() - t0:.0f} s", flush=True)
        del bank
    ckpt.save_torch(path, data)
    return data


def _inputs(split: dict[str, torch.Tensor], rows: torch.Tensor, window: int):
    return (
        split["history"][rows, :, :window],
        split["velocity"][rows],
        split["neighbors"][rows].long(),
        split["rel_pos"][rows],
        split["drag"][rows],
    )


def _rmse(model: DragPredictor, split: dict[str, torch.Tensor], window: int, base: bool) -> float:
    """Root mean square error of the prediction (or of the extrapolation alone), N."""
    total, count = 0.0, 0
    with torch.no_grad():
        for rows in torch.arange(len(split["drag"])).split(512):
            history, velocity, neighbors, rel_pos, drag = _inputs(split, rows, window)
            pred = model.base(history) if base else model(history, velocity, neighbors, rel_pos)
            total += float(((pred - drag) ** 2).sum())
            count += drag.numel()
    return math.sqrt(total / count)


def _standardise(model: DragPredictor, train_data: dict[str, torch.Tensor], window: int) -> None:
    """ALGO LOGIC: standardise inputs and the residual with the training data's statistics."""
    sample = torch.arange(0, len(train_data["drag"]), 7)  # every 7th team-step
    history, velocity, neighbors, rel_pos, drag = _inputs(train_data, sample, window)
    x_i = own_features(history, velocity).reshape(-1, model.own_mean.numel())
    x_ij = edge_features(history, neighbors, rel_pos).reshape(-1, model.edge_mean.numel())
    residual = drag - model.base(history)
    model.own_mean.copy_(x_i.mean(0))
    model.own_std.copy_(x_i.std(0).clamp_min(1e-6))
    model.edge_mean.copy_(x_ij.mean(0))
    model.edge_std.copy_(x_ij.std(0).clamp_min(1e-6))
    model.residual_std.copy_(residual.std().clamp_min(1e-9))


def _train_epoch(
    model: DragPredictor,
    optimizer: torch.optim.Optimizer,
    train_data: dict[str, torch.Tensor],
    args: Args,
    epoch: int,
    generator: torch.Generator,
) -> tuple[float, int]:
    """ALGO LOGIC: one pass over every stride-th team-step, shuffled.

    Returns
    -------
    train_loss : float
        Mean squared error of the residual over the pass, in residual-std units squared.
    updates : int
        Gradient steps taken, count.
    """
    rows_all = torch.arange((epoch - 1) % args.stride, len(train_data["drag"]), args.stride)
    order = rows_all[torch.randperm(len(rows_all), generator=generator)]
    model.train()
    train_loss, updates = 0.0, 0
    for rows in order.split(args.batch_size):
        history, velocity, neighbors, rel_pos, drag = _inputs(train_data, rows, args.window)
        target = (drag - model.base(history)) / model.residual_std  # (B, n, 2)
        loss = ((model.residual(history, velocity, neighbors, rel_pos) - target) ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        train_loss += float(loss.detach()) * len(rows)
        updates += 1
    return train_loss / len(order), updates


def train(args: Args, winds: Mapping[str, WindBank] | None = None) -> dict:
    """Train one predictor; returns the sidecar's summary (RMSEs, epochs, wall time).

    ``winds`` (``{"train": bank, "val": bank}``) replaces the profile's wind files (tests).
    """
    # TRY NOT TO MODIFY: seeding, threads, paths
    t_start = time.time()
    torch.set_num_threads(args.num_threads)
    config = load_config(args.config)
    if not 2 <= args.window <= DATA_WINDOW:
        raise ValueError(f"--window {args.window}: must be in [2, {DATA_WINDOW}]")
    arch = PredictorArch(args.window, args.hidden, args.neighbours, args.base_gain)
    out = Path(args.out or f"checkpoints/{arch.name}/seed{args.seed}.pt")
    data = make_data(args, config, winds)
    train_data, val_data = data["train"], data["val"]
    torch.manual_seed(args.seed)
    generator = torch.Generator().manual_seed(args.seed)
    model = DragPredictor(arch)

    _standardise(model, train_data, args.window)
    optimizer = torch.optim.Adam(model.parameters(), lr=args.learning_rate)

    rmse_base = _rmse(model, val_data, args.window, base=True)
    best = dict(epoch=0, val_rmse_N=_rmse(model, val_data, args.window, base=False))
    best_state = {k: v.clone() for k, v in model.state_dict().items()}
    print(f"{arch.name} seed {args.seed}: val RMSE of the extrapolation {rmse_base:.5f} N")
    curves, steps = [], 0
    for epoch in range(1, args.epochs + 1):
        train_loss, updates = _train_epoch(model, optimizer, train_data, args, epoch, generator)
        steps += updates
        # ALGO LOGIC: the choice of epoch, on the validation fields
        model.eval()
        val_rmse = _rmse(model, val_data, args.window, base=False)
        curves.append(dict(epoch=epoch, train_loss=train_loss, val_rmse_N=val_rmse))
        print(
            f"epoch {epoch}: losses/train_mse {train_loss:.4f} (residual std units), "
            f"losses/val_rmse {val_rmse:.5f} N, {time.time() - t_start:.0f} s",
            flush=True,
        )
        if val_rmse < best["val_rmse_N"]:
            best = dict(epoch=epoch, val_rmse_N=val_rmse)
            best_state = {k: v.clone() for k, v in model.state_dict().items()}

    # TRY NOT TO MODIFY: save through the project's checkpoint convention
    model.load_state_dict(best_state)
    summary = dict(
        val_rmse_base_N=rmse_base,
        best_epoch=best["epoch"],
        val_rmse_N=best["val_rmse_N"],
        curves=curves,
    )
    meta = dict(
        model=arch.name,
        train=asdict(args),
        swarm=asdict(_swarm(config)),
        data_key=data["key"],
        git_commit=ckpt.git_commit(),
        wind_index_sha256=ckpt.sha256_file(Path(config["wind_dir"]) / "index.csv"),
        wall_time_s=round(time.time() - t_start, 1),
        **summary,
    )
    state = {"model": model.state_dict(), "seed": args.seed, "config": asdict(args)}
    ckpt.save_checkpoint(
        out, arch=arch.as_dict(), state=state, global_step=steps, complete=True, meta=meta
    )
    print(f"wrote {out} (epoch {best['epoch']}, val RMSE {best['val_rmse_N']:.5f} N)")
    return summary


def load_drag_predictor(checkpoint: str | Path) -> DragPredictorController:
    """The controller of a checkpoint written by :func:`train` (the evaluate ``--factory``)::

        windswarm evaluate --config config/default.yaml \\
            --factory windswarm.training.drag_predictor:load_drag_predictor \\
            --checkpoint checkpoints/drag_predictor/seed0.pt --out results/x.nc

    Raises
    ------
    CheckpointError
        From :func:`~windswarm.training.checkpoint.load_checkpoint` (bytes, finiteness),
        or a checkpoint that is not a drag predictor's.
    """
    payload = ckpt.load_checkpoint(checkpoint)
    try:
        arch = PredictorArch.from_dict(payload["arch"])
        model = DragPredictor(arch)
        model.load_state_dict(payload["state"]["model"])
    except (KeyError, ValueError, RuntimeError) as exc:
        raise ckpt.CheckpointError(
            f"{checkpoint}: not a drag-predictor checkpoint ({exc})"
        ) from exc
    return DragPredictorController(model, int(payload["state"].get("seed", 0)))


def parse_args(argv: list[str] | None = None) -> Args:
    """:class:`Args` from the command line: ``--field-name value`` for each field."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for field in dataclasses.fields(Args):
        flag = "--" + field.name.replace("_", "-")
        if field.type in ("bool", bool):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=field.default)
        else:
            kind = {"int": int, "float": float}.get(str(field.type), str)
            parser.add_argument(flag, type=kind, default=field.default)
    return Args(**vars(parser.parse_args(argv)))


if __name__ == "__main__":
    if Path.cwd() != PROJECT_ROOT:
        print(f"note: paths are relative to {Path.cwd()}", file=sys.stderr)
    train(parse_args())
