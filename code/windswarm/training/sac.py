"""Soft actor-critic for robot teams (:mod:`windswarm.training.sac`)
==================================================================

SAC (Haarnoja et al. 2018, with a learned temperature) as the paper's Sec. III, read
top to bottom like CleanRL's ``sac_continuous_action.py``: the config, then one loop.
Each robot is an agent with a shared policy ``pi(a_i | s)`` and per-robot soft Q
values ``Q_i(s, a)``; a replay sample is a whole team graph, the losses are means over
robots and graphs. Where the paper is silent the values follow the authors' code
(README fidelity table, "SAC" rows).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F

from windswarm.agents.controller import AgentIO
from windswarm.agents.gcnn import AGGREGATIONS, make_graph
from windswarm.agents.registry import architecture, build_actor, build_critic, get_spec
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import SwarmEnv
from windswarm.training import checkpoint as ckpt
from windswarm.training import heldout
from windswarm.training.buffer import ReplayBuffer
from windswarm.training.progress import CurveWriter, Progress, check_finite
from windswarm.wind.sampler import WindBank


@dataclass
class SACConfig:
    """Settings of a SAC training run (the ``train`` section of a profile)."""

    seed: int = 0
    """Root seed: network initialisation, exploration noise, replay sampling, environments."""
    device: str = "cpu"
    """Torch device of the networks and the simulator."""
    num_threads: int = 1
    """Torch intra-op threads for this run (0: torch's default)."""

    # Algorithm specific arguments
    total_timesteps: int = 5_000_000
    """Team-graph transitions to collect, summed over environments (paper: 5e6 steps)."""
    num_envs: int = 8
    """Environments stepped in lockstep; one step adds num_envs team graphs to the buffer."""
    buffer_size: int = 200_000
    """Replay capacity, team graphs (paper: 2e5)."""
    gamma: float = 0.95
    """Discount factor per control step (code-as-run; 1/15 s steps, horizon ~1.3 s)."""
    tau: float = 0.005
    """Polyak rate of the target critics per update (code-as-run)."""
    batch_size: int | None = None
    """Team graphs per update; null: 1024 // floor(sqrt(n)) (code-as-run, 204 at n = 25)."""
    learning_starts: int = 5000
    """Transitions with uniform random actions before learning starts (code-as-run)."""
    policy_lr: float = 1e-3
    """Adam learning rate of the actor (paper)."""
    q_lr: float = 1e-3
    """Adam learning rate of the critics (paper)."""
    update_ratio: float = 1.0
    """Gradient updates per collected transition (code-as-run: 1)."""
    policy_frequency: int = 1
    """Critic updates per actor (and temperature) update."""
    target_network_frequency: int = 1
    """Critic updates per soft update of the target critics."""
    alpha: float = 0.1
    """Initial entropy temperature (code-as-run); the fixed one when autotune is false."""
    autotune: bool = True
    """Learn the temperature toward target_entropy (paper: learned)."""
    target_entropy: float | None = None
    """Target entropy of pi(. | s) per robot, nats; null: -dim(A) = -2 (code-as-run: -13)."""
    aggregation: str = "mean"
    """Graph layers' neighbour term: mean (code-as-run; = sum with Theta2 / k) or sum (paper)."""
    normalize_obs: bool = True
    """Scale node inputs by mean/std fitted once on the random seed steps, then frozen."""

    # Plumbing
    log_every: int = 20_000
    """Transitions between progress lines and training-curve rows."""
    checkpoint_every: int = 200_000
    """Transitions between resumable saves (taken at the next episode end)."""
    eval_every: int = 200_000
    """Transitions between held-out evaluations (taken at the next episode end); 0: none."""
    eval_envs: int = 4
    """Held-out episodes per evaluation (deterministic policy tanh(mu), fixed seed)."""
    eval_split: str = "test"
    """Wind split of the held-out evaluation (curves only; never used for selection)."""

    def __post_init__(self) -> None:
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(f"train.aggregation = {self.aggregation!r}: choose {AGGREGATIONS}")
        for name in ("total_timesteps", "num_envs", "buffer_size", "eval_envs", "log_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"train.{name} = {getattr(self, name)}: must be >= 1")


def run_name(model: str, seed: int) -> str:
    """``{model}__seed{seed}``: no timestamp, so the same seed gives the same files."""
    return f"{model}__seed{seed}"


def train(
    cfg: SACConfig,
    model: str,
    swarm_cfg: SwarmConfig,
    out: str | Path,
    winds: Callable[[str], WindBank],
    curves: str | Path,
    meta: dict[str, Any] | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Train ``model`` with SAC; write ``out`` (+ JSON sidecar) and the curve CSV ``curves``.

    ``model`` names :data:`windswarm.agents.registry.MODELS`; ``swarm_cfg``'s
    previous-compensation switch is set from it. ``winds(split)`` returns the
    :class:`WindBank` of ``"train"`` or ``cfg.eval_split``. ``meta`` goes to the sidecar,
    ``log`` receives the progress lines. Periodic saves go beside ``out`` and are resumed
    from. Returns ``global_step``, ``updates``, ``wall_time_s`` and ``weights_sha256``;
    raises ``FloatingPointError`` naming the tensor and step if anything turns NaN or inf.
    """
    # PLUMBING: seeding, threads, environments
    spec = get_spec(model)
    if cfg.num_threads > 0:
        torch.set_num_threads(cfg.num_threads)
    swarm_cfg = replace(swarm_cfg, state_prev_compensation=spec.prev_compensation)
    torch.manual_seed(cfg.seed)
    rng = torch.Generator().manual_seed(cfg.seed)
    train_winds = winds("train")
    eval_winds = winds(cfg.eval_split) if cfg.eval_every > 0 else None
    device = train_winds.device
    n, E = swarm_cfg.n, cfg.num_envs
    batch_size = cfg.batch_size or 1024 // math.isqrt(n)
    agent_io = AgentIO(spec)

    def make_envs(episode: int) -> SwarmEnv:
        # episode j runs environment ids [j E, (j + 1) E): fresh, seeded streams every
        # episode, so a run resumed at an episode boundary needs no simulator state
        return SwarmEnv(swarm_cfg, train_winds, E, cfg.seed, first_env=episode * E)

    envs = make_envs(0)

    # ALGO LOGIC: networks, optimisers, temperature
    arch = architecture(model, envs.obs_dim, cfg.aggregation)
    actor = build_actor(arch).to(device)
    qf1, qf2 = build_critic(arch).to(device), build_critic(arch).to(device)  # separate heads
    qf1_target, qf2_target = copy.deepcopy(qf1), copy.deepcopy(qf2)
    q_optimizer = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=cfg.q_lr)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=cfg.policy_lr)
    target_entropy = cfg.target_entropy if cfg.target_entropy is not None else -arch["action_dim"]
    log_alpha = torch.tensor(math.log(cfg.alpha), device=device, requires_grad=cfg.autotune)
    a_optimizer = torch.optim.Adam([log_alpha], lr=cfg.q_lr)
    alpha = log_alpha.exp().item()
    nets = dict(actor=actor, qf1=qf1, qf2=qf2, qf1_target=qf1_target, qf2_target=qf2_target)
    optimizers = dict(
        q_optimizer=q_optimizer, actor_optimizer=actor_optimizer, a_optimizer=a_optimizer
    )
    rb = ReplayBuffer(cfg.buffer_size, n, envs.k, arch["obs_dim"], arch["action_dim"], device)

    # PLUMBING: resume from the last periodic save
    c = dict(
        global_step=0,
        updates=0,
        episodes=0,
        update_budget=0.0,
        last_save=0,
        last_eval=0,
        next_log=cfg.log_every,
        fitted=False,
    )  # counters, saved with the state
    resume_path, replay_path = ckpt.resume_paths(out)
    wall_time_before = 0.0
    if resume_path.exists():
        state, wall_time_before = ckpt.load_training_state(
            resume_path, arch, nets, optimizers, asdict(cfg)
        )
        with torch.no_grad():
            log_alpha.copy_(state["log_alpha"])
        alpha = log_alpha.exp().item()
        rng.set_state(state["rng"])
        torch.set_rng_state(state["torch_rng"])
        rb.load_state_dict(torch.load(replay_path, map_location=device, weights_only=False))
        c.update(state["counters"])
        envs = make_envs(c["episodes"])
        log(f"resumed {resume_path} at global step {c['global_step']}")
    curve_writer = CurveWriter(curves, truncate_after=c["global_step"])
    progress = Progress(cfg.total_timesteps, c["global_step"], c["updates"], n, batch_size, log)
    t_start = time.perf_counter() - wall_time_before

    def save(path: Path, complete: bool, row: dict[str, float] | None = None) -> str:
        wall_time = time.perf_counter() - t_start
        state = ckpt.training_state(nets, optimizers)
        state.update(
            log_alpha=log_alpha.detach().clone(),
            rng=rng.get_state(),
            torch_rng=torch.get_rng_state(),
            config=asdict(cfg),
            counters={**c, "row": row or {}},
        )
        meta_all = {
            "model": model,
            "run_name": run_name(model, cfg.seed),
            "train": asdict(cfg),
            "swarm": asdict(swarm_cfg),
            "git_commit": ckpt.git_commit(),
            "wall_time_s": round(wall_time, 3),
            "updates": c["updates"],
            **(meta or {}),
        }
        return ckpt.save_checkpoint(
            path,
            arch=arch,
            state=state,
            global_step=c["global_step"],
            complete=complete,
            meta=meta_all,
        )

    # PLUMBING: start the game
    obs = envs.reset()
    agent_io.reset(envs)
    x = agent_io.inputs(obs)  # (E, n, F) network input
    episode_return = torch.zeros(E, n, device=device)
    row: dict[str, float] = dict(c.pop("row", {}))
    while c["global_step"] < cfg.total_timesteps:
        # ALGO LOGIC: put action logic here
        if c["global_step"] < cfg.learning_starts:
            actions = torch.rand(E, n, 2, generator=rng).to(device) * 2 - 1  # unit box
        else:
            with torch.no_grad():
                graph = make_graph(obs.neighbors, n, rel_pos=obs.rel_pos)
                actions, _, _ = actor.get_action(x, graph, rng)  # (E, n, 2)

        # PLUMBING: execute the game and log data.
        next_obs, rewards, done, _ = envs.step(agent_io.compensation(actions))
        next_x = agent_io.inputs(next_obs)
        check_finite("reward from the simulator", rewards, c["global_step"])
        check_finite("observation features from the simulator", next_x, c["global_step"])
        episode_return += rewards
        # no terminal states: the 60 s episode end is a time limit, so targets always bootstrap
        rb.add(
            obs=x,
            neighbors=obs.neighbors,
            rel_sum=obs.rel_pos.sum(2),
            actions=actions,
            rewards=rewards,
            next_obs=next_x,
            next_neighbors=next_obs.neighbors,
            next_rel_sum=next_obs.rel_pos.sum(2),
        )
        obs, x = next_obs, next_x
        c["global_step"] += E

        # ALGO LOGIC: training.
        if c["global_step"] >= cfg.learning_starts:
            if cfg.normalize_obs and not c["fitted"]:
                for module in nets.values():
                    module.obs_norm.fit(rb.all_obs())
                c["fitted"] = True
            c["update_budget"] += E * cfg.update_ratio
        while c["update_budget"] >= 1.0:
            c["update_budget"] -= 1.0
            c["updates"] += 1
            step = c["global_step"]
            data = rb.sample(batch_size, rng)
            with torch.no_grad():
                next_state_actions, next_state_log_pi, _ = actor.get_action(
                    data.next_obs, data.next_graph, rng
                )
                qf1_next_target = qf1_target(data.next_obs, next_state_actions, data.next_graph)
                qf2_next_target = qf2_target(data.next_obs, next_state_actions, data.next_graph)
                min_qf_next_target = (
                    torch.min(qf1_next_target, qf2_next_target) - alpha * next_state_log_pi
                )  # (B, n)
                next_q_value = data.rewards + cfg.gamma * min_qf_next_target  # (B, n)

            qf1_a_values = qf1(data.obs, data.actions, data.graph)  # (B, n)
            qf2_a_values = qf2(data.obs, data.actions, data.graph)
            qf1_loss = F.mse_loss(qf1_a_values, next_q_value)
            qf2_loss = F.mse_loss(qf2_a_values, next_q_value)
            qf_loss = qf1_loss + qf2_loss
            check_finite("qf_loss (critics)", qf_loss, step)

            # optimize the model
            q_optimizer.zero_grad()
            qf_loss.backward()
            q_optimizer.step()

            if c["updates"] % cfg.policy_frequency == 0:
                pi, log_pi, _ = actor.get_action(data.obs, data.graph, rng)  # (B, n, 2), (B, n)
                qf1_pi = qf1(data.obs, pi, data.graph)
                qf2_pi = qf2(data.obs, pi, data.graph)
                min_qf_pi = torch.min(qf1_pi, qf2_pi)
                actor_loss = (alpha * log_pi - min_qf_pi).mean()
                check_finite("actor_loss", actor_loss, step)

                actor_optimizer.zero_grad()
                # gradients of the actor only: the critics' weight gradients are not needed here
                actor_loss.backward(inputs=list(actor.parameters()))
                actor_optimizer.step()

                if cfg.autotune:
                    alpha_loss = (-log_alpha.exp() * (log_pi.detach() + target_entropy)).mean()
                    a_optimizer.zero_grad()
                    alpha_loss.backward()
                    a_optimizer.step()
                    alpha = log_alpha.exp().item()
                    check_finite("alpha (temperature)", log_alpha, step)
                    row["losses/alpha_loss"] = alpha_loss.item()
                row["losses/actor_loss"] = actor_loss.item()

            # update the target networks
            if c["updates"] % cfg.target_network_frequency == 0:
                with torch.no_grad():
                    for param, target_param in zip(
                        [*qf1.parameters(), *qf2.parameters()],
                        [*qf1_target.parameters(), *qf2_target.parameters()],
                        strict=True,
                    ):
                        target_param.lerp_(param, cfg.tau)  # tau p + (1 - tau) p_target
            row.update(
                {
                    "losses/qf1_values": qf1_a_values.mean().item(),
                    "losses/qf1_loss": qf1_loss.item(),
                    "losses/qf2_loss": qf2_loss.item(),
                    "losses/qf_loss": qf_loss.item() / 2.0,
                    "losses/alpha": alpha,
                }
            )

        # PLUMBING: episode end, evaluation, logging, checkpoints
        if done:
            c["episodes"] += 1
            row["charts/episode_return"] = episode_return.mean().item()  # per robot, summed
            episode_return.zero_()
            if eval_winds is not None and c["global_step"] - c["last_eval"] >= cfg.eval_every:
                row["charts/eval_position_error"] = heldout.position_error(
                    actor, model, swarm_cfg, eval_winds, cfg.eval_envs, cfg.seed + 1
                )
                c["last_eval"] = c["global_step"]
        if c["global_step"] >= c["next_log"] or c["global_step"] >= cfg.total_timesteps:
            c["next_log"] += cfg.log_every
            row.update(progress.rates(c["global_step"], c["updates"]))
            curve_writer.write(c["global_step"], c["episodes"], row)
            progress.line(c["global_step"], c["episodes"], row)
            row = {key: value for key, value in row.items() if key.startswith("losses/")}
        if done and c["global_step"] < cfg.total_timesteps:
            if c["global_step"] - c["last_save"] >= cfg.checkpoint_every:
                c["last_save"] = c["global_step"]
                save(resume_path, complete=False, row=row)
                ckpt.save_torch(replay_path, rb.state_dict())
                log(f"saved {resume_path} at global step {c['global_step']}")
            envs = make_envs(c["episodes"])
            obs = envs.reset()
            agent_io.reset(envs)
            x = agent_io.inputs(obs)

    digest = save(Path(out), complete=True)
    for path in (resume_path, ckpt.sidecar_path(resume_path), replay_path):
        path.unlink(missing_ok=True)
    curve_writer.close()
    wall_time = time.perf_counter() - t_start
    log(
        f"wrote {out} (sha256 {digest[:12]}) after {c['global_step']} transitions, "
        f"{c['updates']} updates, {wall_time:.0f} s"
    )
    return {
        "global_step": c["global_step"],
        "updates": c["updates"],
        "wall_time_s": wall_time,
        "weights_sha256": digest,
    }
