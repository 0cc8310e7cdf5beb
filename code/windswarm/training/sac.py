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
from windswarm.swarm.env import Observation, SwarmEnv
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
    """Root seed of the run: network initialisation, exploration noise, replay sampling,
    environments."""
    device: str = "cpu"
    """Torch device of the networks and the simulator."""
    num_threads: int = 1
    """Torch intra-op threads of the run, count (0: torch's default)."""

    # Algorithm specific arguments
    total_timesteps: int = 5_000_000
    """Team-graph transitions to collect, summed over environments, count (paper: 5e6 steps)."""
    num_envs: int = 8
    """Environments stepped in lockstep, count; one step adds num_envs team graphs to the buffer."""
    buffer_size: int = 200_000
    """Replay capacity, team graphs (paper: 2e5)."""
    gamma: float = 0.95
    """Discount factor per control step, dimensionless (code-as-run; 1/15 s steps, horizon
    ~1.3 s)."""
    tau: float = 0.005
    """Polyak rate of the target critics per update, dimensionless (code-as-run)."""
    batch_size: int | None = None
    """Team graphs per update, count; null: 1024 // floor(sqrt(n)) (code-as-run, 204 at n = 25)."""
    learning_starts: int = 5000
    """Transitions with uniform random actions before learning starts, count (code-as-run)."""
    policy_lr: float = 1e-3
    """Adam learning rate of the actor, per update (paper)."""
    q_lr: float = 1e-3
    """Adam learning rate of the critics and the temperature, per update (paper)."""
    update_ratio: float = 1.0
    """Gradient updates per collected transition, ratio (code-as-run: 1)."""
    policy_frequency: int = 1
    """Critic updates per actor and temperature update, count."""
    target_network_frequency: int = 1
    """Critic updates per soft update of the target critics, count."""
    alpha: float = 0.1
    """Initial entropy temperature, nats^-1 reward units (code-as-run); the fixed one when
    autotune is false."""
    autotune: bool = True
    """Learn the temperature toward target_entropy (paper: learned)."""
    target_entropy: float | None = None
    """Target entropy of pi(. | s) per robot, nats; null: -dim(A) = -2 (code-as-run: -13)."""
    aggregation: str = "mean"
    """Neighbour term of the graph layers: mean (code-as-run; = sum with Theta2 / k) or sum
    (paper)."""
    normalize_obs: bool = True
    """Scale the node inputs by their mean and std over the random seed steps, then frozen."""
    graph_layers: int = 2
    """Graph layers of the GCNN encoders, each 64 wide (paper: 2; code-as-run: 3)."""

    # Plumbing
    log_every: int = 20_000
    """Transitions between progress lines and training-curve rows, count."""
    checkpoint_every: int = 200_000
    """Transitions between resumable saves, count (taken at the next episode end)."""
    eval_every: int = 200_000
    """Transitions between held-out evaluations, count (taken at the next episode end); 0: none."""
    eval_envs: int = 4
    """Held-out episodes per evaluation (deterministic policy tanh(mu), fixed seed)."""
    eval_split: str = "val"
    """Wind split of the held-out evaluation during training (curves only; never used for
    selection)."""
    val_fields: int = 5
    """Recorded train fields held out as the validation split, count (never trained on)."""
    snapshots: tuple[int, ...] = ()
    """Transitions at which a complete copy ``<checkpoint>.step<N>.pt`` is kept (budget studies:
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
        # ALGO LOGIC: the critics toward the soft Bellman target
        qf1_a_values, qf1_loss, qf2_loss, qf_loss = self._critic_losses(data, rng, alpha)
        check_finite_blaming("qf_loss (critics)", qf_loss, step, self.nets)
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()

        # ALGO LOGIC: the actor and the temperature, every policy_frequency updates
        out: dict[str, Tensor] = {}
        if updates % self.policy_frequency == 0:
            out.update(self._actor_step(data, rng, alpha, step))

        # ALGO LOGIC: the target critics, every target_network_frequency updates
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

    def _critic_losses(
        self, data: Batch, rng: torch.Generator, alpha: float
    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Q1(s, a) (B, n) and the losses of Q1, Q2 and their sum."""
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
        return qf1_a_values, qf1_loss, qf2_loss, qf1_loss + qf2_loss

    def _actor_step(
        self, data: Batch, rng: torch.Generator, alpha: float, step: int
    ) -> dict[str, Tensor]:
        """One step of the actor and (autotuned) of the temperature; their losses."""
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

        out: dict[str, Tensor] = {}
        if self.autotune:
            alpha_loss = (-self.log_alpha.exp() * (log_pi.detach() + self.target_entropy)).mean()
            self.a_optimizer.zero_grad()
            alpha_loss.backward()
            self.a_optimizer.step()
            check_finite("alpha (temperature)", self.log_alpha, step)
            out["losses/alpha_loss"] = alpha_loss.detach()
        out["losses/actor_loss"] = actor_loss.detach()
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


@dataclass
class Counters:
    """What a run has done so far: saved with its state, so that a resumed run goes on."""

    global_step: int = 0
    """Transitions collected, summed over environments."""
    updates: int = 0
    """Gradient updates made."""
    episodes: int = 0
    """Episodes completed (of num_envs environments each)."""
    update_budget: float = 0.0
    """Updates owed: update_ratio per transition once learning has started."""
    last_save: int = 0
    """global_step of the last resumable save."""
    last_eval: int = 0
    """global_step of the last held-out evaluation."""
    next_log: int = 0
    """global_step of the next curve row."""
    fitted: bool = False
    """Whether the input normalisation has been fitted (on the random seed steps)."""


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
    # PLUMBING: seeding, threads, environments, networks, replay
    run = _Run.start(cfg, model, swarm_cfg, out, winds, curves, meta, log)
    E, n, t = cfg.num_envs, run.swarm_cfg.n, run.t

    # PLUMBING: start the game
    obs, x = run.reset()
    episode_return = torch.zeros(E, n, device=run.device)
    losses: dict[str, torch.Tensor] = {}  # of the last update, read (a host sync) when logged
    while t.global_step < cfg.total_timesteps:
        # ALGO LOGIC: put action logic here
        actions = run.act(obs, x)

        # PLUMBING: execute the game and store the transition
        next_obs, next_x, rewards, done = run.env_step(actions)
        episode_return += rewards
        run.store(obs, x, actions, rewards, next_obs, next_x)
        obs, x = next_obs, next_x
        t.global_step += E

        # ALGO LOGIC: training
        if t.global_step >= cfg.learning_starts:
            run.fit_normalisation()
            t.update_budget += E * cfg.update_ratio
        while t.update_budget >= 1.0:
            t.update_budget -= 1.0
            t.updates += 1
            data = run.rb.sample(run.batch_size, run.rng)
            losses.update(run.learner.update(data, run.rng, t.updates, t.global_step))

        # PLUMBING: episode end and held-out evaluation
        if done:
            t.episodes += 1
            run.row["charts/episode_return"] = episode_return.mean().item()  # per robot, summed
            episode_return.zero_()
            run.evaluate()

        # PLUMBING: curve row and progress line
        if t.global_step >= t.next_log or t.global_step >= cfg.total_timesteps:
            run.write_row(losses)

        # PLUMBING: snapshot, resumable save, next episode
        if done and t.global_step < cfg.total_timesteps:
            run.keep_snapshot()
            run.save_resume_state(losses)
            obs, x = run.reset(new_envs=True)

    return run.finish()


@dataclass(eq=False)
class _Run:
    """One SAC run between the steps of :func:`train`: its settings, state and files."""

    cfg: SACConfig
    model: str
    swarm_cfg: SwarmConfig
    out: Path
    meta: dict[str, Any]
    log: Callable[[str], None]
    train_winds: WindBank
    eval_winds: WindBank | None
    rng: torch.Generator
    agent_io: AgentIO
    arch: dict[str, Any]
    learner: SACLearner
    rb: ReplayBuffer
    batch_size: int
    t: Counters
    row: dict[str, float]
    """The curve row being filled (its ``losses/*`` carry over to the next)."""
    curve_writer: CurveWriter
    progress: Progress
    t_start: float
    envs: SwarmEnv

    @classmethod
    def start(
        cls,
        cfg: SACConfig,
        model: str,
        swarm_cfg: SwarmConfig,
        out: str | Path,
        winds: Callable[[str], WindBank],
        curves: str | Path,
        meta: dict[str, Any] | None,
        log: Callable[[str], None],
    ) -> _Run:
        """Seed, build the networks and the replay, and resume from a periodic save."""
        spec = get_spec(model)
        if cfg.num_threads > 0:
            torch.set_num_threads(cfg.num_threads)
        swarm_cfg = replace(swarm_cfg, state_prev_compensation=spec.prev_compensation)
        torch.manual_seed(cfg.seed)
        train_winds = winds("train")
        eval_winds = winds(cfg.eval_split) if cfg.eval_every > 0 else None
        device = train_winds.device
        rng = make_generator(cfg.seed, device)  # every draw of the loop fills a tensor on device
        n = swarm_cfg.n
        envs = _make_envs(swarm_cfg, train_winds, cfg, episode=0)
        arch = architecture(model, envs.obs_dim, cfg.aggregation, cfg.graph_layers)
        learner = SACLearner.build(arch, cfg, device)
        rb = ReplayBuffer(cfg.buffer_size, n, envs.k, arch["obs_dim"], arch["action_dim"], device)
        t, row, saved_rows, wall_time_before = Counters(next_log=cfg.log_every), {}, None, 0.0
        resume_path, replay_path = ckpt.resume_paths(out)
        if resume_path.exists():
            t, row, saved_rows, wall_time_before = _resume(
                resume_path, replay_path, arch, learner, rb, rng, cfg
            )
            envs = _make_envs(swarm_cfg, train_winds, cfg, episode=t.episodes)
            log(f"resumed {resume_path} at global step {t.global_step}")
        batch_size = cfg.batch_size or 1024 // math.isqrt(n)
        return cls(
            cfg=cfg,
            model=model,
            swarm_cfg=swarm_cfg,
            out=Path(out),
            meta=meta or {},
            log=log,
            train_winds=train_winds,
            eval_winds=eval_winds,
            rng=rng,
            agent_io=AgentIO(spec),
            arch=arch,
            learner=learner,
            rb=rb,
            batch_size=batch_size,
            t=t,
            row=row,
            # the curve rows so far come from the resume state: the CSV may have been deleted
            curve_writer=CurveWriter(curves, truncate_after=t.global_step, rows=saved_rows),
            progress=Progress(cfg.total_timesteps, t.global_step, t.updates, n, batch_size, log),
            t_start=time.perf_counter() - wall_time_before,
            envs=envs,
        )

    @property
    def device(self) -> torch.device:
        return self.train_winds.device

    def reset(self, new_envs: bool = False) -> tuple[Observation, Tensor]:
        """Start an episode (in fresh environments: ``new_envs``); its observation and input."""
        if new_envs:
            self.envs = _make_envs(self.swarm_cfg, self.train_winds, self.cfg, self.t.episodes)
        obs = self.envs.reset()
        self.agent_io.reset(self.envs)
        return obs, self.agent_io.inputs(obs)  # (E, n, F) network input

    def act(self, obs: Observation, x: Tensor) -> Tensor:
        """Actions (E, n, 2) in the unit box: uniform before learning starts, then pi's."""
        E, n, step = self.cfg.num_envs, self.swarm_cfg.n, self.t.global_step
        if step < self.cfg.learning_starts:
            return torch.rand(E, n, 2, generator=self.rng, device=self.device) * 2 - 1
        with torch.no_grad():
            graph = make_graph(obs.neighbors, n, rel_pos=obs.rel_pos)
            actions, _, _ = self.learner.actor.get_action(x, graph, self.rng)  # (E, n, 2)
        check_finite_blaming("actions of the actor", actions, step, self.learner.nets)
        return actions

    def env_step(self, actions: Tensor) -> tuple[Observation, Tensor, Tensor, bool]:
        """Step the environments: next observation and input, rewards (E, n), done."""
        step = self.t.global_step
        try:
            next_obs, rewards, done, _ = self.envs.step(self.agent_io.compensation(actions))
        except FloatingPointError as err:  # the simulator names its source; add the step
            raise FloatingPointError(f"{err} (at global step {step})") from err
        next_x = self.agent_io.inputs(next_obs)
        check_finite("reward from the simulator", rewards, step)
        check_finite("observation features from the simulator", next_x, step)
        return next_obs, next_x, rewards, done

    def store(self, obs, x, actions, rewards, next_obs, next_x) -> None:
        """Add the step's E team graphs to the replay."""
        # no terminal states: the 60 s episode end is a time limit, so targets always bootstrap
        self.rb.add(
            obs=x,
            neighbors=obs.neighbors,
            rel_sum=obs.rel_pos.sum(2),
            actions=actions,
            rewards=rewards,
            next_obs=next_x,
            next_neighbors=next_obs.neighbors,
            next_rel_sum=next_obs.rel_pos.sum(2),
        )

    def fit_normalisation(self) -> None:
        """Fit the input normalisation once, on the replay of the random seed steps."""
        if self.cfg.normalize_obs and not self.t.fitted:
            for module in self.learner.nets.values():
                module.obs_norm.fit(self.rb.all_obs())
            self.t.fitted = True

    def evaluate(self) -> None:
        """The held-out evaluation, when eval_every transitions have passed since the last."""
        cfg, t = self.cfg, self.t
        if self.eval_winds is not None and t.global_step - t.last_eval >= cfg.eval_every:
            self.row["charts/eval_position_error"] = heldout.position_error(
                self.learner.actor,
                self.model,
                self.swarm_cfg,
                self.eval_winds,
                cfg.eval_envs,
                cfg.seed + 1,
            )
            t.last_eval = t.global_step

    def write_row(self, losses: dict[str, Tensor]) -> None:
        """A curve row and a progress line; the losses carry over to the next row."""
        t = self.t
        t.next_log += self.cfg.log_every
        self.row.update(loss_values(losses))
        self.row.update(self.progress.rates(t.global_step, t.updates))
        self.curve_writer.write(t.global_step, t.episodes, self.row)
        self.progress.line(t.global_step, t.episodes, self.row)
        self.row = {key: value for key, value in self.row.items() if key.startswith("losses/")}

    def keep_snapshot(self) -> None:
        """A complete copy ``<out>.step<N>.pt`` at each of cfg.snapshots."""
        if self.t.global_step in self.cfg.snapshots:
            path = snapshot_path(self.out, self.t.global_step)
            self.save(path, complete=True)
            self.log(f"kept snapshot {path}")

    def save_resume_state(self, losses: dict[str, Tensor]) -> None:
        """The resumable save, when checkpoint_every transitions have passed since the last."""
        t = self.t
        if t.global_step - t.last_save >= self.cfg.checkpoint_every:
            t.last_save = t.global_step
            self.row.update(loss_values(losses))
            resume_path, _ = ckpt.resume_paths(self.out)
            self.save(resume_path, complete=False, row=self.row)
            self.log(f"saved {resume_path} at global step {t.global_step}")

    def save(self, path: Path, complete: bool, row: dict[str, float] | None = None) -> str:
        """Write a checkpoint: complete (the networks) or the resume state (replay too)."""
        cfg, learner = self.cfg, self.learner
        wall_time = time.perf_counter() - self.t_start
        state = ckpt.training_state(learner.nets, learner.optimizers)
        state.update(
            log_alpha=learner.log_alpha.detach().clone(),
            rng=self.rng.get_state(),
            torch_rng=torch.get_rng_state(),
            config=asdict(cfg),
            counters={**asdict(self.t), "row": row or {}},
        )
        if not complete:  # the resume state: replay and curve rows too, in one file
            state.update(replay=self.rb.state_dict(), curves=list(self.curve_writer.rows))
        meta_all = {
            "model": self.model,
            "run_name": run_name(self.model, cfg.seed),
            "train": asdict(cfg),
            "swarm": asdict(self.swarm_cfg),
            "git_commit": ckpt.git_commit(),
            "wall_time_s": round(wall_time, 3),
            "updates": self.t.updates,
            **self.meta,
        }
        return ckpt.save_checkpoint(
            path,
            arch=self.arch,
            state=state,
            global_step=self.t.global_step,
            complete=complete,
            meta=meta_all,
        )

    def finish(self) -> dict[str, Any]:
        """The final checkpoint; the resume state removed; what :func:`train` returns."""
        digest = self.save(self.out, complete=True)
        resume_path, replay_path = ckpt.resume_paths(self.out)
        for path in (resume_path, ckpt.sidecar_path(resume_path), replay_path):
            path.unlink(missing_ok=True)
        self.curve_writer.close()
        wall_time = time.perf_counter() - self.t_start
        t = self.t
        self.log(
            f"wrote {self.out} (sha256 {digest[:12]}) after {t.global_step} transitions, "
            f"{t.updates} updates, {wall_time:.0f} s"
        )
        return {
            "global_step": t.global_step,
            "updates": t.updates,
            "wall_time_s": wall_time,
            "weights_sha256": digest,
        }


def _make_envs(swarm_cfg: SwarmConfig, winds: WindBank, cfg: SACConfig, episode: int) -> SwarmEnv:
    # episode j runs environment ids [j E, (j + 1) E): fresh, seeded streams every
    # episode, so a run resumed at an episode boundary needs no simulator state
    E = cfg.num_envs
    return SwarmEnv(swarm_cfg, winds, E, cfg.seed, first_env=episode * E)


def _resume(
    resume_path: Path,
    replay_path: Path,
    arch: dict[str, Any],
    learner: SACLearner,
    rb: ReplayBuffer,
    rng: torch.Generator,
    cfg: SACConfig,
) -> tuple[Counters, dict[str, float], list | None, float]:
    """Load a periodic save into the learner, replay and generators (in place).

    Returns the counters, the curve row being filled, the curve rows so far and the wall
    time before the save, s.
    """
    state, wall_time_before = ckpt.load_training_state(
        resume_path, arch, learner.nets, learner.optimizers, asdict(cfg)
    )
    with torch.no_grad():
        learner.log_alpha.copy_(state["log_alpha"])
    rng.set_state(state["rng"])
    torch.set_rng_state(state["torch_rng"])
    if "replay" in state:  # one file holds the whole resume state
        rb.load_state_dict(state["replay"])
    else:  # a resume state saved before the replay moved into it
        rb.load_state_dict(torch.load(replay_path, map_location=rng.device, weights_only=True))
    counters = dict(state["counters"])
    row = dict(counters.pop("row", {}))
    t = replace(Counters(next_log=cfg.log_every), **counters)
    return t, row, state.get("curves"), wall_time_before
