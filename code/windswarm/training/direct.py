"""The best memoryless policy, found directly (:mod:`windswarm.training.direct`)
=============================================================================

Optimises a deterministic policy ``f_c = f_max tanh(mu(s))`` without RL, on real episodes
of the TRAIN fields, for one of two objectives:

- ``reward``: the paper's reward as the simulator computes it (mean over robots and steps);
- ``position``: the true position error ``||r_d - r||`` (m), mean over the steps from 10 s
  on (the headline's 10-60 s window).

Two optimisers:

- ``apg``, analytic policy gradient: back-propagation through the differentiable copy of
  the simulator (:class:`~windswarm.swarm.differentiable.DifferentiableSwarm`), truncated
  every ``window`` control steps (the state carries on, its graph is cut), one Adam step
  per window;
- ``cmaes``: a small CMA-ES (Hansen's, written out below) on the linear policy, each
  candidate scored on the same batch of episodes of the real simulator.

Policies: the actor of the full GCNN or the Base MLP, initialised from a shipped SAC
checkpoint, and a linear policy ``mu = W s~ + b`` on the normalised state
``s~ = (s - loc) / scale`` (the Base MLP checkpoint's input scaling), started at zero
(tracking only). The linear policy is saved as an exact Base-MLP actor (:func:`embed_linear`),
so every result is a checkpoint that ``windswarm evaluate --method mlp_base`` or ``full``
runs like SAC's.

Choices are made on the VALIDATION fields: ``train`` keeps a snapshot of the policy every
``val_every`` batches (APG) or generations (CMA-ES); ``select`` runs each in
``val_starts`` episodes of every validation field of the real simulator and saves the one
with the best validation objective (the start included)::

    python -m windswarm.training.direct run --config config/default.yaml --policy full \\
        --objective reward --out checkpoints/direct/full__reward.pt

.. autosummary::

   DirectConfig   settings of one run
   LinearPolicy   tanh(W s~ + b)
   embed_linear   a LinearPolicy as an exactly equal Base-MLP actor
   CMAES          the evolution strategy
   episode_objectives  both objectives of a controller on a batch of real episodes
   validate       the same on the validation fields
   optimise       one run on the train fields, returns its snapshots
   select         the snapshot with the best validation objective
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from windswarm.agents.controller import LearnedController
from windswarm.agents.gcnn import make_graph
from windswarm.agents.policy import Actor
from windswarm.config import load_config, section
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import CompensationController
from windswarm.swarm.differentiable import DifferentiableSwarm, SimState
from windswarm.swarm.env import Observation, SwarmEnv
from windswarm.swarm.winds import split_field_ids
from windswarm.training import checkpoint as ckpt
from windswarm.wind.dataset import field_path
from windswarm.wind.sampler import WindBank

POLICIES = ("full", "mlp_base", "linear")
OBJECTIVES = ("reward", "position")
METHODS = ("apg", "cmaes")
SCORE_FROM_S = 10.0  # the position objective averages the steps from 10 s on (headline)
TRAIN_STREAM, VAL_STREAM = 0x64697274, 0x64697276  # "dirt", "dirv": apart from SAC's streams
LINEAR_INIT = "checkpoints/mlp_base/seed0.pt"  # the linear policy's input scaling


@dataclass
class DirectConfig:
    """Settings of one direct optimisation."""

    policy: str = "full"
    """``full`` or ``mlp_base`` (a SAC actor) or ``linear``."""
    objective: str = "reward"
    """``reward`` (the paper's) or ``position`` (10-60 s position error)."""
    method: str = "apg"
    """``apg`` (gradient through the simulator) or ``cmaes`` (linear policy only)."""
    init: str = ""
    """Checkpoint the actor starts from (default: ``checkpoints/<policy>/seed0.pt``; the
    linear policy takes its input scaling from the Base MLP's)."""
    episodes: int = 12
    """APG: training batches of ``num_envs`` episodes, count. CMA-ES: generations."""
    num_envs: int = 16
    """Teams per batch (each in a field drawn from the train split), count."""
    window: int = 30
    """Control steps per truncated back-propagation window (30 = 2 s), count."""
    lr: float = 3e-4
    """Adam step size (the linear policy: ``lr_linear``)."""
    lr_linear: float = 3e-2
    """Adam step size of the linear policy's weights."""
    grad_clip: float = 1.0
    """Bound of the gradient's norm per update."""
    popsize: int = 12
    """CMA-ES candidates per generation, count."""
    sigma0: float = 0.3
    """CMA-ES initial step size, in units of the normalised state's weights."""
    val_every: int = 3
    """Validation every this many batches (APG) or generations (CMA-ES), count."""
    val_starts: int = 2
    """Validation episodes per validation field, count."""
    seed: int = 0
    """Root seed of the training episodes and of CMA-ES."""
    threads: int = 1
    """Torch intra-op threads."""

    def __post_init__(self) -> None:
        for name, value, choices in (
            ("policy", self.policy, POLICIES),
            ("objective", self.objective, OBJECTIVES),
            ("method", self.method, METHODS),
        ):
            if value not in choices:
                raise ValueError(f"--{name} {value!r}: choose one of {', '.join(choices)}")
        if self.method == "cmaes" and self.policy != "linear":
            raise ValueError("--method cmaes optimises the linear policy only (--policy linear)")
        for name in ("episodes", "num_envs", "window", "popsize", "val_every", "val_starts"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} {getattr(self, name)}: must be >= 1")
        if not self.init:
            source = (
                LINEAR_INIT if self.policy == "linear" else f"checkpoints/{self.policy}/seed0.pt"
            )
            self.init = source


# ---------------------------------------------------------------- policies


class LinearPolicy(nn.Module):
    """``a = tanh(W (s - loc) / scale + b)`` per robot, in the unit box.

    Parameters
    ----------
    loc, scale : Tensor, shape (F,)
        Input scaling (a SAC actor's :class:`~windswarm.agents.policy.Normalizer`).
    """

    def __init__(self, loc: Tensor, scale: Tensor) -> None:
        super().__init__()
        self.register_buffer("loc", loc.detach().clone().float())
        self.register_buffer("scale", scale.detach().clone().float())
        self.weight = nn.Parameter(torch.zeros(2, loc.numel()))  # zero: tracking only
        self.bias = nn.Parameter(torch.zeros(2))

    def forward(self, features: Tensor) -> Tensor:
        """features (E, n, F) -> unit action (E, n, 2)."""
        x = (features.float() - self.loc) / self.scale
        return torch.tanh(x @ self.weight.t() + self.bias)

    @property
    def flat(self) -> np.ndarray:
        """W and b as one float64 vector (CMA-ES's parameters)."""
        return torch.cat([self.weight.detach().flatten(), self.bias.detach()]).double().numpy()

    @torch.no_grad()
    def set_flat(self, x: np.ndarray) -> None:
        """Set W and b from :attr:`flat`'s layout."""
        x = torch.as_tensor(x, dtype=torch.float32)
        k = self.weight.numel()
        self.weight.copy_(x[:k].view_as(self.weight))
        self.bias.copy_(x[k:])


@torch.no_grad()
def embed_linear(policy: LinearPolicy, template: Actor) -> Actor:
    """A Base-MLP actor whose ``tanh(mu)`` is ``policy``'s action (float32 rounding).

    The first encoder layer computes ``y = W s~ + b`` and ``-y``; the ReLU layers after it
    pass ``relu(y)`` and ``relu(-y)`` on unchanged (identity weights), and the output layer
    returns ``mu = relu(y) - relu(-y) = y``; the log-std head is zero.

    Parameters
    ----------
    policy : LinearPolicy
    template : Actor
        A Base-MLP actor (its architecture is kept, its weights replaced).
    """
    actor = copy.deepcopy(template)
    actor.obs_norm.loc.copy_(policy.loc)
    actor.obs_norm.scale.copy_(policy.scale)
    linears = [m for m in (*actor.encoder.modules(), *actor.decoder.modules())]
    linears = [m for m in linears if isinstance(m, nn.Linear)]
    for layer in linears:
        layer.weight.zero_()
        layer.bias.zero_()
    first, *middle, last = linears
    first.weight[:2] = policy.weight
    first.weight[2:4] = -policy.weight
    first.bias[:2] = policy.bias
    first.bias[2:4] = -policy.bias
    for layer in middle:  # relu(y) >= 0 passes a ReLU unchanged
        layer.weight[:4, :4] = torch.eye(4)
    last.weight[0, 0], last.weight[0, 2] = 1.0, -1.0  # mu_x
    last.weight[1, 1], last.weight[1, 3] = 1.0, -1.0  # mu_y
    return actor


class LinearController(CompensationController):
    """A :class:`LinearPolicy` as a compensation controller of the real simulator."""

    name = "direct_linear"
    label = "linear policy (direct)"

    def __init__(self, policy: LinearPolicy) -> None:
        self.policy = policy

    @torch.no_grad()
    def __call__(self, obs: Observation) -> Tensor:
        return self.policy(obs.features) * self.bound


def _action(policy: nn.Module, state: SimState, sim: DifferentiableSwarm) -> Tensor:
    """Unit action (E, n, 2) of ``policy`` in ``state``, with gradients."""
    if isinstance(policy, LinearPolicy):
        return policy(state.features)
    neighbors, rel_pos = state.graph(sim.k)
    graph = make_graph(neighbors, sim.n, rel_pos=rel_pos.float())
    return torch.tanh(policy(state.features.float(), graph)[0])  # tanh(mu): deterministic


def _controller(policy: nn.Module, model: str) -> CompensationController:
    if isinstance(policy, LinearPolicy):
        return LinearController(policy)
    return LearnedController(policy, model)


# ---------------------------------------------------------------- objectives


def _first_scored_step(cfg: SwarmConfig) -> int:
    """First step count whose state the position objective scores (t >= 10 s)."""
    return math.ceil(SCORE_FROM_S / cfg.dt - 1e-9)


@torch.no_grad()
def episode_objectives(
    controller: CompensationController,
    cfg: SwarmConfig,
    winds: WindBank,
    num_envs: int,
    seed: int,
    fields: Tensor | None = None,
) -> dict[str, float]:
    """Both objectives of ``controller`` on one batch of episodes of the real simulator.

    Parameters
    ----------
    controller : CompensationController
    cfg : SwarmConfig
    winds : WindBank
    num_envs : int
        Episodes, run together, count.
    seed : int
        Seed of the episodes (``SwarmEnv(..., seed)``).
    fields : LongTensor, shape (num_envs,), optional
        Field of each episode (default: drawn).

    Returns
    -------
    dict
        ``reward``: mean reward over robots, steps and episodes (dimensionless);
        ``position``: mean position error over the steps from 10 s on, m.
    """
    env = SwarmEnv(cfg, winds, num_envs, seed=seed)
    obs = env.reset(fields)
    controller.reset(env)
    first = _first_scored_step(cfg)
    reward, error, scored = 0.0, 0.0, 0
    for step in range(1, cfg.episode_steps + 1):
        obs, r, _, info = env.step(controller(obs))
        reward += float(r.double().mean())
        if step >= first:
            error += float(info["position_error"].mean())
            scored += 1
    return {"reward": reward / cfg.episode_steps, "position": error / max(scored, 1)}


def validate(
    controller: CompensationController, cfg: SwarmConfig, winds: WindBank, starts: int, seed: int
) -> dict[str, float]:
    """:func:`episode_objectives` of ``starts`` episodes in every field of ``winds`` (the
    validation fields; episode ``i`` in field ``i mod F``)."""
    E = winds.num_fields * starts
    return episode_objectives(controller, cfg, winds, E, seed, torch.arange(E) % winds.num_fields)


def _loss(objective: str, state: SimState, first: int) -> Tensor | None:
    """This step's term of the objective (lower is better), or None if it scores nothing."""
    if objective == "reward":
        return -state.reward.mean()
    return state.position_error.mean() if state.step >= first else None


def _score(objective: str, result: dict[str, float]) -> float:
    """Validation result -> the objective to minimise."""
    return -result["reward"] if objective == "reward" else result["position"]


# ---------------------------------------------------------------- CMA-ES


class CMAES:
    """CMA-ES with rank-one and rank-mu updates and cumulative step-size adaptation
    (Hansen 2016, "The CMA Evolution Strategy: A Tutorial", default parameters).

    Parameters
    ----------
    mean : ndarray, shape (N,)
    sigma : float
    popsize : int
    rng : numpy.random.Generator
    """

    def __init__(self, mean: np.ndarray, sigma: float, popsize: int, rng: np.random.Generator):
        N = mean.size
        self.N, self.lam, self.mu = N, popsize, popsize // 2
        w = np.log(self.mu + 0.5) - np.log(np.arange(1, self.mu + 1))
        self.w = w / w.sum()
        self.mueff = 1.0 / np.sum(self.w**2)
        self.cc = (4 + self.mueff / N) / (N + 4 + 2 * self.mueff / N)
        self.cs = (self.mueff + 2) / (N + self.mueff + 5)
        self.c1 = 2 / ((N + 1.3) ** 2 + self.mueff)
        self.cmu = min(
            1 - self.c1, 2 * (self.mueff - 2 + 1 / self.mueff) / ((N + 2) ** 2 + self.mueff)
        )
        self.damps = 1 + 2 * max(0.0, math.sqrt((self.mueff - 1) / (N + 1)) - 1) + self.cs
        self.chi_n = math.sqrt(N) * (1 - 1 / (4 * N) + 1 / (21 * N**2))
        self.mean, self.sigma, self.rng = mean.astype(np.float64), float(sigma), rng
        self.pc, self.ps = np.zeros(N), np.zeros(N)
        self.B, self.D, self.C = np.eye(N), np.ones(N), np.eye(N)
        self.generation = 0

    def ask(self) -> np.ndarray:
        """``popsize`` candidates, shape (popsize, N)."""
        z = self.rng.standard_normal((self.lam, self.N))
        return self.mean + self.sigma * (z * self.D) @ self.B.T

    def tell(self, x: np.ndarray, f: np.ndarray) -> None:
        """Update from the candidates ``x`` and their costs ``f`` (lower is better)."""
        order = np.argsort(f)
        best = x[order[: self.mu]]
        old = self.mean
        self.mean = self.w @ best
        y_w = (self.mean - old) / self.sigma
        c_invsqrt = self.B @ np.diag(1 / self.D) @ self.B.T
        self.ps = (1 - self.cs) * self.ps + math.sqrt(self.cs * (2 - self.cs) * self.mueff) * (
            c_invsqrt @ y_w
        )
        self.generation += 1
        ps_norm = np.linalg.norm(self.ps) / math.sqrt(1 - (1 - self.cs) ** (2 * self.generation))
        hsig = float(ps_norm / self.chi_n < 1.4 + 2 / (self.N + 1))
        self.pc = (1 - self.cc) * self.pc + hsig * math.sqrt(
            self.cc * (2 - self.cc) * self.mueff
        ) * y_w
        ys = (best - old) / self.sigma
        self.C = (
            (1 - self.c1 - self.cmu) * self.C
            + self.c1 * (np.outer(self.pc, self.pc) + (1 - hsig) * self.cc * (2 - self.cc) * self.C)
            + self.cmu * (ys.T * self.w) @ ys
        )
        self.sigma *= math.exp((self.cs / self.damps) * (np.linalg.norm(self.ps) / self.chi_n - 1))
        self.C = (self.C + self.C.T) / 2
        d2, self.B = np.linalg.eigh(self.C)
        self.D = np.sqrt(np.maximum(d2, 1e-20))


# ---------------------------------------------------------------- the run


def _episode_seed(root: int, stream: int, index: int) -> int:
    return int(np.random.SeedSequence([root, stream, index]).generate_state(1, np.uint32)[0])


def validation_seed(seed: int) -> int:
    """Seed of the validation episodes of a run with root ``seed`` (the same at every check)."""
    return _episode_seed(seed, VAL_STREAM, 0)


class _Progress:
    """One line per batch: rate and ETA."""

    def __init__(self, total: int, what: str) -> None:
        self.total, self.what, self.start = total, what, time.perf_counter()

    def line(self, done: int, text: str) -> None:
        elapsed = time.perf_counter() - self.start
        rate = done / elapsed if elapsed > 0 else float("nan")
        eta = (self.total - done) / rate if rate > 0 else float("nan")
        print(
            f"[{done}/{self.total} {self.what}] {rate * 60:.2f}/min, elapsed {elapsed:.0f} s, "
            f"ETA {eta:.0f} s | {text}",
            flush=True,
        )


def _policy(dcfg: DirectConfig) -> tuple[nn.Module, Actor, str]:
    """The policy a run starts from, the loaded initial actor and the model it is saved as."""
    template, _ = ckpt.load_actor(dcfg.init)
    if dcfg.policy == "linear":
        policy: nn.Module = LinearPolicy(template.obs_norm.loc, template.obs_norm.scale)
    else:
        policy = copy.deepcopy(template)
    return policy, template, "mlp_base" if dcfg.policy == "linear" else dcfg.policy


Keep = Callable[[int, float], None]
"""``keep(done, train_objective)``: snapshot the policy after ``done`` batches/generations."""


def _apg_episode(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    sim: DifferentiableSwarm,
    policy: nn.Module,
    optimizer: torch.optim.Optimizer,
    batch: int,
) -> tuple[float, int]:
    """One batch of episodes, one Adam step per window: (mean loss term, updates)."""
    first = _first_scored_step(cfg)
    state = sim.reset(_episode_seed(dcfg.seed, TRAIN_STREAM, batch))
    total, count, updates = 0.0, 0, 0
    for w0 in range(0, cfg.episode_steps, dcfg.window):
        steps = min(dcfg.window, cfg.episode_steps - w0)
        scores_any = dcfg.objective == "reward" or w0 + steps >= first
        with torch.set_grad_enabled(scores_any):  # nothing to learn before 10 s
            terms = []
            for _ in range(steps):
                state = sim.step(state, _action(policy, state, sim) * sim.force_bound)
                term = _loss(dcfg.objective, state, first)
                if term is not None:
                    terms.append(term)
        if terms:
            loss = torch.stack(terms).mean()
            optimizer.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(policy.parameters(), dcfg.grad_clip)
            optimizer.step()
            total += float(loss.detach()) * len(terms)
            count += len(terms)
            updates += 1
        state = state.detach()  # truncate: the next window starts a new graph
    return total / max(count, 1), updates


def _run_apg(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    train: WindBank,
    policy: nn.Module,
    keep: Keep,
    progress: _Progress,
) -> None:
    """ALGO LOGIC: truncated back-propagation through the simulator, one Adam step a window."""
    sim = DifferentiableSwarm(cfg, train, dcfg.num_envs)
    lr = dcfg.lr_linear if dcfg.policy == "linear" else dcfg.lr
    optimizer = torch.optim.Adam(policy.parameters(), lr=lr)
    for p in policy.parameters():
        p.requires_grad_(True)
    for batch in range(dcfg.episodes):
        train_obj, updates = _apg_episode(dcfg, cfg, sim, policy, optimizer, batch)
        keep(batch + 1, train_obj)
        progress.line(batch + 1, f"train objective {train_obj:.5f} ({updates} updates)")


def _run_cmaes(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    train: WindBank,
    policy: LinearPolicy,
    model: str,
    keep: Keep,
    progress: _Progress,
) -> None:
    """ALGO LOGIC: CMA-ES, every candidate of a generation on the same real episodes."""
    rng = np.random.default_rng(np.random.SeedSequence([dcfg.seed, TRAIN_STREAM]))
    es = CMAES(policy.flat, dcfg.sigma0, dcfg.popsize, rng)
    for gen in range(dcfg.episodes):
        seed = _episode_seed(dcfg.seed, TRAIN_STREAM, gen)  # fields drawn from it
        candidates, costs = es.ask(), []
        for x in candidates:
            policy.set_flat(x)
            result = episode_objectives(_controller(policy, model), cfg, train, dcfg.num_envs, seed)
            costs.append(_score(dcfg.objective, result))
        es.tell(candidates, np.asarray(costs))
        policy.set_flat(es.mean)
        keep(gen + 1, float(np.mean(costs)))
        progress.line(
            gen + 1,
            f"candidates' mean {np.mean(costs):.5f}, best {min(costs):.5f}, sigma {es.sigma:.3g}",
        )


def optimise(dcfg: DirectConfig, cfg: SwarmConfig, train: WindBank) -> list[dict[str, Any]]:
    """Run one direct optimisation on the train fields; keep a snapshot every ``val_every``
    batches (APG) or generations (CMA-ES) for :func:`select`.

    Parameters
    ----------
    dcfg : DirectConfig
    cfg : SwarmConfig
        The profile's simulator settings (those the initial checkpoint was trained with).
    train : WindBank
        The train fields.

    Returns
    -------
    list of dict
        Snapshots, the start first: ``batch`` (batches or generations done), ``state``
        (the policy's state dict), ``train_objective`` (of the last batch; NaN at the start).
    """
    torch.manual_seed(dcfg.seed)
    torch.set_num_threads(dcfg.threads)
    policy, _, model = _policy(dcfg)
    snapshots = [
        {"batch": 0, "state": copy.deepcopy(policy.state_dict()), "train_objective": float("nan")}
    ]
    progress = _Progress(dcfg.episodes, "batches" if dcfg.method == "apg" else "generations")

    def keep(done: int, train_obj: float) -> None:
        if done % dcfg.val_every == 0 or done == dcfg.episodes:
            state = copy.deepcopy(policy.state_dict())
            snapshots.append({"batch": done, "state": state, "train_objective": train_obj})

    if dcfg.method == "apg":
        _run_apg(dcfg, cfg, train, policy, keep, progress)
    else:
        _run_cmaes(dcfg, cfg, train, policy, model, keep, progress)
    return snapshots


def select(
    dcfg: DirectConfig, cfg: SwarmConfig, snapshots: list[dict[str, Any]], val: WindBank
) -> tuple[nn.Module, list[dict[str, Any]], Actor]:
    """Validate every snapshot (real simulator, ``val_starts`` episodes per validation field)
    and return the one with the best validation objective.

    Returns
    -------
    policy : nn.Module
        The selected snapshot, in eval mode.
    history : list of dict
        Per snapshot: ``batch``, ``train_objective``, ``val_reward`` (dimensionless),
        ``val_position_m`` and ``val_objective`` (the one minimised).
    template : Actor
        The initial actor (the template of the linear policy's embedding).
    """
    policy, template, model = _policy(dcfg)
    seed = validation_seed(dcfg.seed)
    history, best, best_score = [], None, math.inf
    progress = _Progress(len(snapshots), "snapshots validated")
    for i, snap in enumerate(snapshots):
        policy.load_state_dict(snap["state"])
        policy.eval()
        result = validate(_controller(policy, model), cfg, val, dcfg.val_starts, seed)
        score = _score(dcfg.objective, result)
        history.append(
            {
                "batch": snap["batch"],
                "train_objective": snap["train_objective"],
                "val_reward": result["reward"],
                "val_position_m": result["position"],
                "val_objective": score,
            }
        )
        if score < best_score:
            best, best_score = snap, score
        progress.line(i + 1, f"batch {snap['batch']}: val objective {score:.5f}")
    policy.load_state_dict(best["state"])
    return policy.eval(), history, template


# ---------------------------------------------------------------- command line


def _bank(data_dir: Path, ids: list[int]) -> WindBank:
    return WindBank.from_files([field_path(i, data_dir) for i in ids])


def _splits(config: dict[str, Any]) -> tuple[Path, list[int], list[int]]:
    data_dir = Path(config["wind_dir"])
    val_fields = int(config.get("train", {}).get("val_fields", 0))
    seed = int(config.get("seed", 0))
    train = split_field_ids(data_dir, "train", val_fields, seed)
    return data_dir, train, split_field_ids(data_dir, "val", val_fields, seed)


def snapshots_path(out: Path) -> Path:
    """Where ``train`` keeps the snapshots of the run whose checkpoint is ``out``:
    ``results/direct/snapshots/<name>.pt`` for ``checkpoints/direct/<name>.pt``, and
    ``results/direct/snapshots/<cell>/<name>.pt`` for a cell's ``.../direct/<cell>/<name>.pt``
    (not shipped; a cell's runs must not overwrite the default cell's snapshots)."""
    out = Path(out)
    cell = () if out.parent.name in ("direct", "") else (out.parent.name,)
    return Path("results", "direct", "snapshots", *cell, f"{out.stem}.pt")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m windswarm.training.direct",
        description=__doc__.split("\n\n")[1] + "\n\n'train' optimises and keeps snapshots; "
        "'select' validates them and writes the checkpoint; 'run' does both.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("stage", choices=("train", "select", "run"))
    p.add_argument("--config", required=True, help="profile YAML (swarm, train.val_fields, seed)")
    p.add_argument("--out", required=True, type=Path, help="checkpoint, checkpoints/direct/x.pt")
    p.add_argument(
        "--train-ids",
        type=int,
        nargs="+",
        help="train-split field ids to train on (default: the whole train split)",
    )
    defaults = DirectConfig()
    docs = {
        "policy": "full, mlp_base or linear",
        "objective": "reward (the paper's) or position (10-60 s error, m)",
        "method": "apg (gradient through the simulator) or cmaes (linear policy)",
        "episodes": "APG batches or CMA-ES generations",
        "num_envs": "teams per batch",
        "window": "control steps per truncated BPTT window",
        "val_every": "snapshot (validated later) every this many batches or generations",
        "val_starts": "validation episodes per validation field",
    }
    for f in dataclasses.fields(DirectConfig):
        value = getattr(defaults, f.name)
        p.add_argument(
            f"--{f.name.replace('_', '-')}",
            type=type(value) if f.name != "init" else str,
            default=None,
            help=f"{docs.get(f.name, f.name.replace('_', ' '))} (default {value!r})",
        )
    return p


def _settings(
    args: argparse.Namespace,
) -> tuple[DirectConfig, SwarmConfig, Path, list[int], list[int]]:
    """The run's settings, the simulator's, the wind folder and the train and val field ids.

    Raises
    ------
    ValueError, OSError
        A bad option or profile, or train ids outside the train split.
    """
    names = [f.name for f in dataclasses.fields(DirectConfig)]
    dcfg = DirectConfig(**{k: getattr(args, k) for k in names if getattr(args, k) is not None})
    config = load_config(args.config)
    cfg = section(config, "swarm", SwarmConfig)
    data_dir, train_ids, val_ids = _splits(config)
    if args.train_ids:
        unknown = sorted(set(args.train_ids) - set(train_ids))
        if unknown:
            raise ValueError(f"--train-ids {unknown}: not in the train split {train_ids}")
        train_ids = sorted(args.train_ids)
    return dcfg, cfg, data_dir, train_ids, val_ids


def _train_stage(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    data_dir: Path,
    train_ids: list[int],
    snap_path: Path,
    argv: list[str],
) -> None:
    """Optimise on the train fields and save the snapshots (and how they were made)."""
    wall = time.perf_counter()
    print(
        f"direct {dcfg.method} of {dcfg.policy} for {dcfg.objective}: train fields {train_ids}",
        flush=True,
    )
    snapshots = optimise(dcfg, cfg, _bank(data_dir, train_ids))
    record = {
        "config": dataclasses.asdict(dcfg),
        "train_ids": train_ids,
        "snapshots": snapshots,
        "wall_time_s": round(time.perf_counter() - wall, 1),
        "command": ["python", "-m", "windswarm.training.direct", *argv],
    }
    snap_path.parent.mkdir(parents=True, exist_ok=True)
    ckpt.save_torch(snap_path, record)
    print(f"wrote {len(snapshots)} snapshots to {snap_path}", flush=True)


def _checkpoint_meta(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    record: dict[str, Any],
    data_dir: Path,
    val_ids: list[int],
    history: list[dict[str, Any]],
    selected: dict[str, Any],
) -> dict[str, Any]:
    """The sidecar of the selected policy's checkpoint (``selected``: its row of ``history``)."""
    source = json.loads(ckpt.sidecar_path(dcfg.init).read_text())
    return {
        "model": "mlp_base" if dcfg.policy == "linear" else dcfg.policy,
        "command": record["command"],
        "git_commit": ckpt.git_commit(),
        "wind_index_sha256": ckpt.sha256_file(data_dir / "index.csv"),
        "swarm": dataclasses.asdict(cfg),
        # the SAC training of the initial weights (what the evaluation's staleness check reads)
        "train": source.get("train", {}),
        "direct": {
            **dataclasses.asdict(dcfg),
            "init_sha256": ckpt.sha256_file(dcfg.init),
            "train_ids": record["train_ids"],
            "val_ids": val_ids,
            "selected_batch": selected["batch"],
            "history": history,
        },
        "wall_time_s": record["wall_time_s"],
    }


def _select_stage(
    dcfg: DirectConfig,
    cfg: SwarmConfig,
    record: dict[str, Any],
    data_dir: Path,
    val_ids: list[int],
    out: Path,
) -> None:
    """Validate the snapshots and write the best one as a checkpoint at ``out``."""
    print(f"validating on fields {val_ids}", flush=True)
    policy, history, template = select(dcfg, cfg, record["snapshots"], _bank(data_dir, val_ids))
    actor = embed_linear(policy, template) if isinstance(policy, LinearPolicy) else policy
    payload = ckpt.load_checkpoint(dcfg.init)
    selected = min(history, key=lambda row: row["val_objective"])
    meta = _checkpoint_meta(dcfg, cfg, record, data_dir, val_ids, history, selected)
    ckpt.save_checkpoint(
        out,
        arch=payload["arch"],
        state={"actor": actor.state_dict()},
        global_step=int(payload["global_step"]),
        complete=True,
        meta=meta,
    )
    print(
        f"selected batch {selected['batch']} (val objective {selected['val_objective']:.5f}); "
        f"wrote {out}",
        flush=True,
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m windswarm.training.direct {train,select,run}``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    try:
        dcfg, cfg, data_dir, train_ids, val_ids = _settings(args)
    except (ValueError, OSError) as exc:
        print(f"windswarm.training.direct: {exc}", file=sys.stderr)
        return 2
    snap_path = snapshots_path(args.out)
    if args.stage in ("train", "run"):
        _train_stage(dcfg, cfg, data_dir, train_ids, snap_path, argv)
        if args.stage == "train":
            return 0
    record = torch.load(snap_path, weights_only=True)
    if record["config"] != dataclasses.asdict(dcfg):
        print(
            f"windswarm.training.direct: {snap_path} was trained with other settings: "
            f"{record['config']}",
            file=sys.stderr,
        )
        return 2
    _select_stage(dcfg, cfg, record, data_dir, val_ids, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
