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
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import torch
import torch.nn.functional as F

from windswarm.agents.controller import agent_input, to_compensation
from windswarm.agents.gcnn import make_graph
from windswarm.agents.registry import architecture, build_actor, build_critic, get_spec
from windswarm.training import checkpoint as ckpt
from windswarm.training.buffer import ReplayBuffer
from windswarm.training.progress import CurveWriter, Progress, check_finite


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
    aggregation: str = "sum"
    """Neighbour aggregation of the graph layers: sum (paper's equation) or mean (code-as-run)."""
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


class EnvFactory(Protocol):
    def __call__(self, split: str, num_envs: int, seed: int, swarm_cfg: Any) -> Any: ...


def run_name(model: str, seed: int) -> str:
    """``{model}__seed{seed}``: no timestamp, so the same seed gives the same files."""
    return f"{model}__seed{seed}"


@torch.no_grad()
def evaluate(actor, env, spec, seed: int) -> float:
    """Mean position error (m) of the deterministic policy over one episode of ``env``."""
    obs, errors = env.reset(seed=seed), []
    controller = spec_controller(spec, env)
    for _ in range(env.cfg.episode_steps):
        x = agent_input(obs, controller, env)
        graph = make_graph(obs.neighbors, env.n, rel_pos=obs.rel_pos)
        mean_action = torch.tanh(actor(x, graph)[0])
        obs, _, done, info = env.step(to_compensation(mean_action, x, controller, env))
        errors.append(info["position_error"].mean())
        if done:
            break
    return float(torch.stack(errors).mean())


def spec_controller(spec, env):
    """The classical controller a residual model adds to (None for the others)."""
    from windswarm.agents.controller import make_base_controller

    return make_base_controller(spec, env)


def train(cfg: SACConfig, model: str, swarm_cfg: Any, out: str | Path, make_env: EnvFactory,
          curves: str | Path, meta: dict[str, Any] | None = None, log=print) -> dict[str, Any]:
    """Train ``model`` with SAC; write ``out`` (+ sidecar) and the curve CSV ``curves``.

    Resumes from ``out``'s ``.resume.pt`` if one exists. Returns the final sidecar fields.
    """
    # PLUMBING: seeding, threads, environments
    spec = get_spec(model)
    if cfg.num_threads > 0:
        torch.set_num_threads(cfg.num_threads)
    device = torch.device(cfg.device if cfg.device != "cuda" or torch.cuda.is_available() else "cpu")
    swarm_cfg = replace(swarm_cfg, state_prev_compensation=spec.prev_compensation)
    torch.manual_seed(cfg.seed)
    rng = torch.Generator(device=device).manual_seed(cfg.seed)
    envs = make_env("train", cfg.num_envs, cfg.seed, swarm_cfg)
    eval_env = make_env(cfg.eval_split, cfg.eval_envs, cfg.seed + 1, swarm_cfg) if cfg.eval_every else None
    controller = spec_controller(spec, envs)
    n, E = envs.n, cfg.num_envs
    batch_size = cfg.batch_size or 1024 // math.isqrt(n)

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
    nets = {"actor": actor, "qf1": qf1, "qf2": qf2, "qf1_target": qf1_target,
            "qf2_target": qf2_target}
    optimizers = {"q_optimizer": q_optimizer, "actor_optimizer": actor_optimizer,
                  "a_optimizer": a_optimizer}
    rb = ReplayBuffer(cfg.buffer_size, n, envs.k, arch["obs_dim"], arch["action_dim"], device)

    # PLUMBING: resume from the last periodic save
    c = {"global_step": 0, "updates": 0, "episodes": 0, "update_budget": 0.0, "wall_time": 0.0,
         "last_save": 0, "last_eval": 0, "next_log": cfg.log_every, "fitted": False}
    resume_path, replay_path = ckpt.resume_paths(out)
    if resume_path.exists():
        payload = ckpt.load_checkpoint(resume_path, arch)
        state = payload["state"]
        for name, module in nets.items():
            module.load_state_dict(state[name])
        for name, opt in optimizers.items():
            opt.load_state_dict(state[name])
        with torch.no_grad():
            log_alpha.copy_(state["log_alpha"])
        alpha = log_alpha.exp().item()
        rng.set_state(state["rng"])
        torch.set_rng_state(state["torch_rng"])
        envs.set_rng_state(state["env_rng"])
        rb.load_state_dict(torch.load(replay_path, map_location=device, weights_only=False))
        c.update(state["counters"])
        log(f"resumed {resume_path} at global step {c['global_step']}")
    curve_writer = CurveWriter(curves, truncate_after=c["global_step"])
    progress = Progress(cfg.total_timesteps, c["global_step"], n, batch_size, log)
    t_start = time.perf_counter() - c["wall_time"]

    def save(path: Path, complete: bool) -> str:
        c["wall_time"] = time.perf_counter() - t_start
        state = {name: module.state_dict() for name, module in nets.items()}
        state.update({name: opt.state_dict() for name, opt in optimizers.items()})
        state.update(log_alpha=log_alpha.detach().clone(), rng=rng.get_state(),
                     torch_rng=torch.get_rng_state(), env_rng=envs.get_rng_state(),
                     counters=dict(c))
        meta_all = {"model": model, "run_name": run_name(model, cfg.seed), "train": asdict(cfg),
                    "swarm": asdict(swarm_cfg), "git_commit": ckpt.git_commit(),
                    "wall_time_s": round(c["wall_time"], 3), "updates": c["updates"],
                    **(meta or {})}
        return ckpt.save_checkpoint(path, arch=arch, state=state, global_step=c["global_step"],
                                    complete=complete, meta=meta_all)

    # TRY NOT TO MODIFY: start the game
    obs = envs.reset()
    episode_return = torch.zeros(E, n, device=device)
    row: dict[str, float] = {}
    while c["global_step"] < cfg.total_timesteps:
        # ALGO LOGIC: put action logic here
        x = agent_input(obs, controller, envs)  # (E, n, F)
        graph = make_graph(obs.neighbors, n, rel_pos=obs.rel_pos)
        if c["global_step"] < cfg.learning_starts:
            actions = torch.rand(E, n, 2, generator=rng, device=device) * 2 - 1  # unit box
        else:
            with torch.no_grad():
                actions, _, _ = actor.get_action(x, graph, rng)

        # TRY NOT TO MODIFY: execute the game and log data.
        next_obs, rewards, done, info = envs.step(to_compensation(actions, x, controller, envs))
        check_finite("reward from the simulator", rewards, c["global_step"])
        next_x = agent_input(next_obs, controller, envs)
        check_finite("next observation features", next_x, c["global_step"])
        episode_return += rewards
        # no terminal states: the 60 s episode end is a time limit, so targets always bootstrap
        rb.add(obs=x, neighbors=obs.neighbors, rel_sum=obs.rel_pos.sum(2), actions=actions,
               rewards=rewards, next_obs=next_x, next_neighbors=next_obs.neighbors,
               next_rel_sum=next_obs.rel_pos.sum(2))
        obs = next_obs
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
                    data.next_obs, data.next_graph, rng)
                qf1_next_target = qf1_target(data.next_obs, next_state_actions, data.next_graph)
                qf2_next_target = qf2_target(data.next_obs, next_state_actions, data.next_graph)
                min_qf_next_target = torch.min(qf1_next_target, qf2_next_target) \
                    - alpha * next_state_log_pi  # (B, n)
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
                    for net, target in ((qf1, qf1_target), (qf2, qf2_target)):
                        for param, target_param in zip(net.parameters(), target.parameters()):
                            target_param.lerp_(param, cfg.tau)
            row.update({"losses/qf1_values": qf1_a_values.mean().item(),
                        "losses/qf1_loss": qf1_loss.item(), "losses/qf2_loss": qf2_loss.item(),
                        "losses/qf_loss": qf_loss.item() / 2.0, "losses/alpha": alpha})

        # PLUMBING: episode end, evaluation, logging, checkpoints
        if done:
            c["episodes"] += 1
            row["charts/episode_return"] = episode_return.mean().item()  # per robot, summed
            episode_return.zero_()
            if eval_env is not None and c["global_step"] - c["last_eval"] >= cfg.eval_every:
                row["charts/eval_position_error"] = evaluate(actor, eval_env, spec, cfg.seed + 1)
                c["last_eval"] = c["global_step"]
        if c["global_step"] >= c["next_log"] or c["global_step"] >= cfg.total_timesteps:
            c["next_log"] += cfg.log_every
            row.update(progress.rates(c["global_step"], c["updates"]))
            curve_writer.write(c["global_step"], c["episodes"], row)
            progress.line(c["global_step"], c["episodes"], row)
            row = {key: value for key, value in row.items() if key.startswith("losses/")}
        if done:
            obs = envs.reset()
            finished = c["global_step"] >= cfg.total_timesteps
            if not finished and c["global_step"] - c["last_save"] >= cfg.checkpoint_every:
                c["last_save"] = c["global_step"]
                save(resume_path, complete=False)
                ckpt.save_torch(replay_path, rb.state_dict())
                log(f"saved {resume_path} at global step {c['global_step']}")

    digest = save(Path(out), complete=True)
    resume_path.unlink(missing_ok=True)
    ckpt.sidecar_path(resume_path).unlink(missing_ok=True)
    replay_path.unlink(missing_ok=True)
    curve_writer.close()
    log(f"wrote {out} (sha256 {digest[:12]}) after {c['global_step']} transitions, "
        f"{c['updates']} updates, {c['wall_time']:.0f} s")
    return {"global_step": c["global_step"], "updates": c["updates"],
            "wall_time_s": c["wall_time"], "weights_sha256": digest}
