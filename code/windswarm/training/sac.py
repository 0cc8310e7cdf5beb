"""Soft actor-critic for robot teams (:mod:`windswarm.training.sac`)
==================================================================

SAC (Haarnoja et al. 2018, with a learned temperature) as the paper's Sec. III, read
top to bottom like CleanRL's ``sac_continuous_action.py``: the config, then one loop.
Each robot is an agent with a shared policy ``pi(a_i | s)`` and per-robot soft Q
values ``Q_i(s, a)``; a replay sample is a whole team graph, the losses are means over
robots and graphs. Where the paper is silent the values follow the authors' code
(docs/fidelity.md, "SAC" row).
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
from torch import Tensor

from windswarm.agents.controller import AgentIO
from windswarm.agents.gcnn import AGGREGATIONS, make_graph
from windswarm.agents.policy import Actor, SoftQNetwork
from windswarm.agents.registry import architecture, build_actor, build_critic, get_spec
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rng import make_generator
from windswarm.training import checkpoint as ckpt
from windswarm.training import heldout
from windswarm.training.buffer import Batch, ReplayBuffer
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
    graph_layers: int = 2
    """Graph layers of the GCNN encoders, 64 wide (paper: 2; code-as-run: 3)."""

    # Plumbing
    log_every: int = 20_000
    """Transitions between progress lines and training-curve rows."""
    checkpoint_every: int = 200_000
    """Transitions between resumable saves (taken at the next episode end)."""
    eval_every: int = 200_000
    """Transitions between held-out evaluations (taken at the next episode end); 0: none."""
    eval_envs: int = 4
    """Held-out episodes per evaluation (deterministic policy tanh(mu), fixed seed)."""
    eval_split: str = "val"
    """Wind split of the held-out evaluation (curves only; never used for selection)."""
    val_fields: int = 5
    """Recorded train fields held out as the validation split (never trained on), count."""
    snapshots: tuple[int, ...] = ()
    """Transitions at which a complete copy ``<out>.step<N>.pt`` is kept (budget studies:
    nothing in the run depends on total_timesteps, so a snapshot is the shorter run)."""

    def __post_init__(self) -> None:
        self.snapshots = tuple(int(s) for s in self.snapshots)
        bad = [s for s in self.snapshots if s < 1 or s > self.total_timesteps]
        if bad:
            raise ValueError(
                f"train.snapshots: {bad} outside [1, total_timesteps = {self.total_timesteps}]"
            )
        if self.graph_layers < 1:
            raise ValueError(f"train.graph_layers = {self.graph_layers}: must be >= 1")
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(f"train.aggregation = {self.aggregation!r}: choose {AGGREGATIONS}")
        if self.eval_split not in ("train", "val", "test"):
            raise ValueError(f"train.eval_split = {self.eval_split!r}: choose train, val or test")
        for name in ("total_timesteps", "num_envs", "buffer_size", "eval_envs", "log_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"train.{name} = {getattr(self, name)}: must be >= 1")


@dataclass(eq=False)
class SACLearner:
    """The networks, optimisers and temperature of one SAC run, and its update.

    :meth:`update` is the one SAC update: the training loop calls it, and so does
    ``code/benchmarks/bench_sac.py``, so the update that is timed is the one that trains.
    """

    actor: Actor
    qf1: SoftQNetwork
    qf2: SoftQNetwork
    qf1_target: SoftQNetwork
    qf2_target: SoftQNetwork
    q_optimizer: torch.optim.Optimizer
    actor_optimizer: torch.optim.Optimizer
    a_optimizer: torch.optim.Optimizer
    log_alpha: Tensor
    """log of the entropy temperature alpha (a leaf with a gradient when autotuned)."""
    gamma: float
    tau: float
    target_entropy: float
    """Target entropy per robot, nats."""
    autotune: bool
    policy_frequency: int = 1
    target_network_frequency: int = 1

    @classmethod
    def build(cls, arch: dict[str, Any], cfg: SACConfig, device: str | torch.device) -> SACLearner:
        """Fresh networks of ``arch`` (drawn from torch's global generator) on ``device``."""
        actor = build_actor(arch).to(device)
        qf1, qf2 = build_critic(arch).to(device), build_critic(arch).to(device)  # separate heads
        # foreach: the same numbers as the per-tensor loop, in a few kernels instead of 10 per
        # tensor (fused=True is faster still but rounds differently)
        q_optimizer = torch.optim.Adam(
            [*qf1.parameters(), *qf2.parameters()], lr=cfg.q_lr, foreach=True
        )
        actor_optimizer = torch.optim.Adam(actor.parameters(), lr=cfg.policy_lr, foreach=True)
        log_alpha = torch.tensor(math.log(cfg.alpha), device=device, requires_grad=cfg.autotune)
        target_entropy = cfg.target_entropy
        return cls(
            actor=actor,
            qf1=qf1,
            qf2=qf2,
            qf1_target=copy.deepcopy(qf1),
            qf2_target=copy.deepcopy(qf2),
            q_optimizer=q_optimizer,
            actor_optimizer=actor_optimizer,
            a_optimizer=torch.optim.Adam([log_alpha], lr=cfg.q_lr),
            log_alpha=log_alpha,
            gamma=cfg.gamma,
            tau=cfg.tau,
            target_entropy=-arch["action_dim"] if target_entropy is None else target_entropy,
            autotune=cfg.autotune,
            policy_frequency=cfg.policy_frequency,
            target_network_frequency=cfg.target_network_frequency,
        )

    @property
    def nets(self) -> dict[str, torch.nn.Module]:
        """The five networks by their checkpoint names."""
        return dict(
            actor=self.actor,
            qf1=self.qf1,
            qf2=self.qf2,
            qf1_target=self.qf1_target,
            qf2_target=self.qf2_target,
        )

    @property
    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        """The three optimisers by their checkpoint names."""
        return dict(
            q_optimizer=self.q_optimizer,
            actor_optimizer=self.actor_optimizer,
            a_optimizer=self.a_optimizer,
        )

    def update(
        self, data: Batch, rng: torch.Generator, updates: int, step: int
    ) -> dict[str, Tensor]:
        """One SAC update on a replay batch.

        The critic step (soft Bellman target from the target critics), every
        ``policy_frequency`` updates the actor and temperature steps, and every
        ``target_network_frequency`` updates the Polyak average of the target critics.

        Parameters
        ----------
        data : Batch
            B team graphs from :meth:`ReplayBuffer.sample`.
        rng : torch.Generator
            Source of the policy samples, on the networks' device.
        updates : int
            Number of this update, counted from 1 (sets the actor and target schedule).
        step : int
            Global step, for error messages.

        Returns
        -------
        dict of str to Tensor
            The curve columns ``losses/*`` of this update as 0-d tensors (``.item()`` them
            when logging: reading them every update would cost a host sync each).

        Raises
        ------
        FloatingPointError
            A loss or the temperature is NaN or inf, naming it, the step and any network
            whose weights are non-finite.
        """
        alpha = self.log_alpha.exp().item()
        with torch.no_grad():
            next_state_actions, next_state_log_pi, _ = self.actor.get_action(
                data.next_obs, data.next_graph, rng
            )
            qf1_next_target = self.qf1_target(data.next_obs, next_state_actions, data.next_graph)
            qf2_next_target = self.qf2_target(data.next_obs, next_state_actions, data.next_graph)
            min_qf_next_target = (
                torch.min(qf1_next_target, qf2_next_target) - alpha * next_state_log_pi
            )  # (B, n)
            # no terminal states: the episode end is a time limit, so targets always bootstrap
            next_q_value = data.rewards + self.gamma * min_qf_next_target  # (B, n)

        qf1_a_values = self.qf1(data.obs, data.actions, data.graph)  # (B, n)
        qf2_a_values = self.qf2(data.obs, data.actions, data.graph)
        qf1_loss = F.mse_loss(qf1_a_values, next_q_value)
        qf2_loss = F.mse_loss(qf2_a_values, next_q_value)
        qf_loss = qf1_loss + qf2_loss
        check_finite_blaming("qf_loss (critics)", qf_loss, step, self.nets)

        # optimize the model
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()

        out: dict[str, Tensor] = {}
        if updates % self.policy_frequency == 0:
            pi, log_pi, _ = self.actor.get_action(data.obs, data.graph, rng)  # (B, n, 2), (B, n)
            qf1_pi = self.qf1(data.obs, pi, data.graph)
            qf2_pi = self.qf2(data.obs, pi, data.graph)
            min_qf_pi = torch.min(qf1_pi, qf2_pi)
            actor_loss = (alpha * log_pi - min_qf_pi).mean()
            check_finite_blaming("actor_loss", actor_loss, step, self.nets)

            self.actor_optimizer.zero_grad()
            # gradients of the actor only: the critics' weight gradients are not needed here
            actor_loss.backward(inputs=list(self.actor.parameters()))
            self.actor_optimizer.step()

            if self.autotune:
                alpha_loss = (
                    -self.log_alpha.exp() * (log_pi.detach() + self.target_entropy)
                ).mean()
                self.a_optimizer.zero_grad()
                alpha_loss.backward()
                self.a_optimizer.step()
                check_finite("alpha (temperature)", self.log_alpha, step)
                out["losses/alpha_loss"] = alpha_loss.detach()
            out["losses/actor_loss"] = actor_loss.detach()

        # update the target networks
        if updates % self.target_network_frequency == 0:
            with torch.no_grad():
                # tau p + (1 - tau) p_target, all tensors in one call
                torch._foreach_lerp_(
                    [*self.qf1_target.parameters(), *self.qf2_target.parameters()],
                    [*self.qf1.parameters(), *self.qf2.parameters()],
                    self.tau,
                )
        out.update(
            {
                "losses/qf1_values": qf1_a_values.detach().mean(),
                "losses/qf1_loss": qf1_loss.detach(),
                "losses/qf2_loss": qf2_loss.detach(),
                "losses/qf_loss": qf_loss.detach() / 2.0,
                "losses/alpha": self.log_alpha.detach().exp(),
            }
        )
        return out


def loss_values(losses: dict[str, Tensor]) -> dict[str, float]:
    """The 0-d loss tensors of :meth:`SACLearner.update` as floats, for a curve row."""
    return {key: value.item() for key, value in losses.items()}


def nonfinite_weights(nets: dict[str, torch.nn.Module]) -> list[str]:
    """``network.parameter`` names of every weight tensor holding NaN or inf."""
    return [
        f"{name}.{pname}"
        for name, net in nets.items()
        for pname, p in net.named_parameters()
        if not bool(torch.isfinite(p).all())
    ]


def check_finite_blaming(
    name: str, tensor: Tensor, step: int, nets: dict[str, torch.nn.Module]
) -> None:
    """:func:`check_finite`, and on failure name the networks whose weights are non-finite."""
    if bool(torch.isfinite(tensor).all()):
        return
    bad = nonfinite_weights(nets)
    if bad:
        shown = ", ".join(bad[:4]) + (f" and {len(bad) - 4} more" if len(bad) > 4 else "")
        name = f"{name}: the network weights are non-finite ({shown})"
    check_finite(name, tensor, step)


def run_name(model: str, seed: int) -> str:
    """``{model}__seed{seed}``: no timestamp, so the same seed gives the same files."""
    return f"{model}__seed{seed}"


def snapshot_path(out: str | Path, step: int) -> Path:
    """Where a run writing ``out`` keeps its snapshot at ``step`` transitions."""
    out = Path(out)
    return out.with_name(f"{out.stem}.step{step}{out.suffix}")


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
    train_winds = winds("train")
    eval_winds = winds(cfg.eval_split) if cfg.eval_every > 0 else None
    device = train_winds.device
    rng = make_generator(cfg.seed, device)  # every draw of the loop fills a tensor on device
    n, E = swarm_cfg.n, cfg.num_envs
    batch_size = cfg.batch_size or 1024 // math.isqrt(n)
    agent_io = AgentIO(spec)

    def make_envs(episode: int) -> SwarmEnv:
        # episode j runs environment ids [j E, (j + 1) E): fresh, seeded streams every
        # episode, so a run resumed at an episode boundary needs no simulator state
        return SwarmEnv(swarm_cfg, train_winds, E, cfg.seed, first_env=episode * E)

    envs = make_envs(0)

    # ALGO LOGIC: networks, optimisers, temperature
    arch = architecture(model, envs.obs_dim, cfg.aggregation, cfg.graph_layers)
    learner = SACLearner.build(arch, cfg, device)
    actor, log_alpha = learner.actor, learner.log_alpha
    nets, optimizers = learner.nets, learner.optimizers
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
    wall_time_before, saved_rows = 0.0, None
    if resume_path.exists():
        state, wall_time_before = ckpt.load_training_state(
            resume_path, arch, nets, optimizers, asdict(cfg)
        )
        with torch.no_grad():
            log_alpha.copy_(state["log_alpha"])
        rng.set_state(state["rng"])
        torch.set_rng_state(state["torch_rng"])
        if "replay" in state:  # one file holds the whole resume state
            rb.load_state_dict(state["replay"])
        else:  # a resume state saved before the replay moved into it
            rb.load_state_dict(torch.load(replay_path, map_location=device, weights_only=False))
        saved_rows = state.get("curves")
        c.update(state["counters"])
        envs = make_envs(c["episodes"])
        log(f"resumed {resume_path} at global step {c['global_step']}")
    # the curve rows so far come from the resume state: the CSV may have been deleted
    curve_writer = CurveWriter(curves, truncate_after=c["global_step"], rows=saved_rows)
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
        if not complete:  # the resume state: replay and curve rows too, in one file
            state.update(replay=rb.state_dict(), curves=list(curve_writer.rows))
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
    losses: dict[str, torch.Tensor] = {}  # of the last update, read (a host sync) when logged
    while c["global_step"] < cfg.total_timesteps:
        # ALGO LOGIC: put action logic here
        if c["global_step"] < cfg.learning_starts:
            actions = torch.rand(E, n, 2, generator=rng, device=device) * 2 - 1  # unit box
        else:
            with torch.no_grad():
                graph = make_graph(obs.neighbors, n, rel_pos=obs.rel_pos)
                actions, _, _ = actor.get_action(x, graph, rng)  # (E, n, 2)
            check_finite_blaming("actions of the actor", actions, c["global_step"], nets)

        # PLUMBING: execute the game and log data.
        try:
            next_obs, rewards, done, _ = envs.step(agent_io.compensation(actions))
        except FloatingPointError as err:  # the simulator names its source; add the step
            raise FloatingPointError(f"{err} (at global step {c['global_step']})") from err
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
            data = rb.sample(batch_size, rng)
            losses.update(learner.update(data, rng, c["updates"], c["global_step"]))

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
            row.update(loss_values(losses))
            row.update(progress.rates(c["global_step"], c["updates"]))
            curve_writer.write(c["global_step"], c["episodes"], row)
            progress.line(c["global_step"], c["episodes"], row)
            row = {key: value for key, value in row.items() if key.startswith("losses/")}
        if done and c["global_step"] in cfg.snapshots and c["global_step"] < cfg.total_timesteps:
            save(snapshot_path(out, c["global_step"]), complete=True)
            log(f"kept snapshot {snapshot_path(out, c['global_step'])}")
        if done and c["global_step"] < cfg.total_timesteps:
            if c["global_step"] - c["last_save"] >= cfg.checkpoint_every:
                c["last_save"] = c["global_step"]
                row.update(loss_values(losses))
                save(resume_path, complete=False, row=row)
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
