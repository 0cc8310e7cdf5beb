"""Train a shared per-robot SAC policy with TorchRL on windswarm, then run the frozen protocol.

    python code/examples/torchrl_sac.py --config config/default.yaml \
        --results runs/default/results/torchrl_example.json       # minutes on CPU
    python code/examples/torchrl_sac.py --config config/smoke.yaml --steps 600  # seconds

What it shows: windswarm's TorchRL environment (:class:`windswarm.interfaces.SwarmTorchRLEnv`)
serves TorchRL's own components unchanged — ``ProbabilisticActor`` with a ``TanhNormal``
bounded by the compensation bound, ``ValueOperator`` critics, ``SACLoss``, ``SoftUpdate``
and a ``ReplayBuffer`` — and the trained policy plugs into the frozen evaluation protocol
(:func:`windswarm.evaluation.protocol.evaluate`) as a ``CompensationController``, beside
tracking only and the disturbance observer, on the same test episodes.

The policy is one MLP shared by every robot (the paper's Base MLP, with TorchRL's
networks): each robot's state s_i = e || v || p is one sample, its reward -||beta (.) e_i||_1
its own. Observations are standardised by the mean and spread of the random-action phase,
the normalisation being part of the networks. Training runs a fixed number of team-steps
(``--steps``), so the same seed gives the same policy; the wall time is printed.
``--results`` writes the table it prints (errors, intervals, ratios, the set-up and the
wall time) to a JSON file, the one docs/interfaces.md quotes.
It is a demonstration of the interface, not a tuned model: the paper's models are trained
by ``windswarm train``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from windswarm.config import load_config, section
from windswarm.evaluation import protocol
from windswarm.integrity import atomic_write_text
from windswarm.interfaces import SwarmTorchRLEnv
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import CompensationController, DisturbanceObserver, TrackingOnly
from windswarm.swarm.env import Observation
from windswarm.swarm.winds import load_wind_split, split_field_ids
from windswarm.wind.dataset import field_path
from windswarm.wind.sampler import WindBank

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # shared cores: do not spin-wait

from tensordict import TensorDict  # noqa: E402
from tensordict.nn import NormalParamExtractor, TensorDictModule  # noqa: E402
from torchrl.data import Bounded, LazyTensorStorage, ReplayBuffer  # noqa: E402
from torchrl.envs.utils import ExplorationType, set_exploration_type  # noqa: E402
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator  # noqa: E402
from torchrl.objectives import SACLoss, SoftUpdate  # noqa: E402


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/default.yaml", help="profile YAML")
    p.add_argument("--data-dir", help="wind folder (default: the profile's wind_dir)")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--steps", type=int, default=9000, help="team-steps of training, count")
    p.add_argument("--num-envs", type=int, default=4, help="teams stepped together, count")
    p.add_argument("--train-fields", type=int, default=10, help="first train fields used, count")
    p.add_argument(
        "--train-ids", type=int, nargs="+", help="train field ids to use instead (index.csv ids)"
    )
    p.add_argument("--random-steps", type=int, default=900, help="random-action team-steps")
    p.add_argument("--batch-size", type=int, default=256, help="robot-transitions per update")
    p.add_argument("--updates-per-step", type=float, default=1.0, help="SAC updates per step")
    p.add_argument("--hidden", type=int, default=128, help="units of the two hidden layers")
    p.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    p.add_argument("--gamma", type=float, default=0.95, help="discount (the authors')")
    p.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    p.add_argument("--out", help="also write the policy's evaluation (netCDF) here")
    p.add_argument("--results", type=Path, help="write the result table (JSON) here")
    return p.parse_args(argv)


class Standardize(nn.Module):
    """(x - mean) / std with fixed statistics, the first layer of each network."""

    def __init__(self, mean: torch.Tensor, std: torch.Tensor, width: int) -> None:
        super().__init__()
        pad = width - mean.numel()  # the critic's action inputs pass unchanged (scaled below)
        self.register_buffer("mean", torch.cat([mean, torch.zeros(pad)]))
        self.register_buffer("std", torch.cat([std, torch.ones(pad)]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


def make_actor(obs_dim: int, bound: float, mean, std, hidden: int) -> ProbabilisticActor:
    net = nn.Sequential(
        Standardize(mean, std, obs_dim),
        MLP(in_features=obs_dim, out_features=4, num_cells=[hidden, hidden]),
        NormalParamExtractor(),
    )
    module = TensorDictModule(net, in_keys=["observation"], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        out_keys=["action"],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": -bound, "high": bound},  # the compensation bound, N
        return_log_prob=False,
    )


class Critic(nn.Module):
    def __init__(self, obs_dim: int, bound: float, mean, std, hidden: int) -> None:
        super().__init__()
        self.norm = Standardize(mean, std, obs_dim + 2)
        self.bound = bound
        self.mlp = MLP(in_features=obs_dim + 2, out_features=1, num_cells=[hidden, hidden])

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.norm(torch.cat([obs, action / self.bound], dim=-1)))


class TorchRLController(CompensationController):
    """The trained TorchRL actor as a compensation controller (deterministic: tanh(loc))."""

    name = "torchrl_sac"

    def __init__(self, actor: ProbabilisticActor) -> None:
        self.actor = actor

    @torch.no_grad()
    def __call__(self, obs: Observation) -> torch.Tensor:
        E, n, F = obs.features.shape
        td = TensorDict({"observation": obs.features.reshape(E * n, F)}, batch_size=[E * n])
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            action = self.actor(td)["action"]
        return action.reshape(E, n, 2).double()


def robot_batch(td: TensorDict, E: int, n: int) -> TensorDict:
    """One env step of the group [E, n] as E n independent robot transitions."""
    nxt = td["next"]
    done = nxt["done"].expand(E, n).reshape(-1, 1)  # the time limit ends every robot's episode
    return TensorDict(
        {
            "observation": td["robots", "observation"].reshape(E * n, -1),
            "action": td["robots", "action"].reshape(E * n, 2),
            "next": {
                "observation": nxt["robots", "observation"].reshape(E * n, -1),
                "reward": nxt["robots", "reward"].reshape(E * n, 1),
                "done": done,
                "terminated": nxt["terminated"].expand(E, n).reshape(-1, 1),
            },
        },
        batch_size=[E * n],
    )


def train_fields(data_dir: str, count: int, config: dict, chosen: list[int] | None) -> WindBank:
    """The first ``count`` recorded train fields less the profile's validation fields, or the
    ``chosen`` ones (which must be train fields, and not validation fields)."""
    ids = split_field_ids(data_dir, "train", int(config["train"]["val_fields"]), config["seed"])
    if chosen:
        wrong = sorted(set(chosen) - set(ids))
        if wrong:
            raise SystemExit(
                f"--train-ids {wrong}: not training fields of {data_dir} (test or validation)"
            )
        ids, count = sorted(chosen), len(chosen)
    return WindBank.from_files([field_path(i, data_dir) for i in ids[:count]])


def summary(ds, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-episode mean position error (m) and the field of each episode."""
    err = ds["position_error"].isel(method=0, seed=0).mean(("robot", "time")).values
    return err, ds["field_id"].values


def field_means(err: np.ndarray, fields: np.ndarray) -> np.ndarray:
    return np.array([err[fields == f].mean() for f in np.unique(fields)])


def t_interval(x: np.ndarray, confidence: float) -> tuple[float, float]:
    from scipy import stats

    half = stats.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean() - half), float(x.mean() + half)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    config = load_config(args.config)
    data_dir = args.data_dir or config["wind_dir"]
    swarm_cfg = section(config, "swarm", SwarmConfig)
    eval_cfg = section(config, "evaluation", protocol.EvalConfig)

    # ---- environment: E teams of the protocol's size, train fields only
    train_cfg = protocol.protocol_swarm(swarm_cfg, eval_cfg)
    winds = train_fields(data_dir, args.train_fields, config, args.train_ids)
    env = SwarmTorchRLEnv(train_cfg, winds, args.num_envs, args.seed, graph=False, privileged=False)
    E, n, F, bound = args.num_envs, env.n, env.obs_dim, env.force_bound
    print(
        f"env: {E} teams x {n} robots, state {F}, bound {bound:.3f} N, "
        f"train fields {env.swarm.winds.ids}; {args.steps} team-steps",
        flush=True,
    )

    # ---- random-action phase: fills the buffer and fixes the normalisation
    buffer = ReplayBuffer(storage=LazyTensorStorage(200_000), batch_size=args.batch_size)
    td = env.reset()
    g = torch.Generator().manual_seed(args.seed)
    start = time.perf_counter()
    for _ in range(args.random_steps):
        action = (torch.rand(E, n, 2, generator=g) * 2 - 1) * bound
        td.set(("robots", "action"), action)
        td = env.step(td)
        buffer.extend(robot_batch(td, E, n))
        td = env.reset() if bool(td["next", "done"].all()) else td["next"]
    obs = buffer[: len(buffer)]["observation"]
    mean, std = obs.mean(0), obs.std(0).clamp_min(1e-6)

    # ---- SAC from TorchRL: shared per-robot actor, twin critics, learned temperature
    actor = make_actor(F, bound, mean, std, args.hidden)
    qvalue = ValueOperator(
        Critic(F, bound, mean, std, args.hidden), in_keys=["observation", "action"]
    )
    loss = SACLoss(
        actor, qvalue, num_qvalue_nets=2, loss_function="l2", alpha_init=0.1,
        action_spec=Bounded(-bound, bound, (2,)),  # target entropy -2, one per axis
    )  # fmt: skip
    loss.make_value_estimator(gamma=args.gamma)
    target = SoftUpdate(loss, tau=0.005)
    optim = torch.optim.Adam(loss.parameters(), lr=args.lr)

    updates, credit, ret, episodes, returns = 0, 0.0, torch.zeros(E), 0, []
    for step in range(1, args.steps + 1):
        with torch.no_grad():
            flat = TensorDict(
                {"observation": td["robots", "observation"].reshape(E * n, F)}, batch_size=[E * n]
            )
            td.set(("robots", "action"), actor(flat)["action"].reshape(E, n, 2))
        td = env.step(td)
        buffer.extend(robot_batch(td, E, n))
        ret += td["next", "robots", "reward"].mean((1, 2))
        credit += args.updates_per_step
        while credit >= 1:
            credit -= 1
            losses = loss(buffer.sample().clone())
            total = losses["loss_actor"] + losses["loss_qvalue"] + losses["loss_alpha"]
            optim.zero_grad()
            total.backward()
            optim.step()
            target.step()
            updates += 1
        if bool(td["next", "done"].all()):
            episodes += 1
            returns.append(float(ret.mean()))
            ret.zero_()
            td = env.reset()
            elapsed = time.perf_counter() - start
            eta = elapsed / (args.random_steps + step) * (args.steps - step)
            alpha = float(loss.log_alpha.detach().exp())
            print(
                f"episode {episodes}: mean robot return {returns[-1]:.2f}, step {step}/"
                f"{args.steps}, {updates} updates, alpha {alpha:.3g}, "
                f"{(args.random_steps + step) / elapsed:.0f} team-steps/s, ETA {eta:.0f} s",
                flush=True,
            )
        else:
            td = td["next"]
    train_s = time.perf_counter() - start
    print(f"trained: {args.steps} team-steps, {updates} updates in {train_s:.0f} s", flush=True)

    # ---- the frozen protocol: the same test episodes for every method
    torch.set_num_threads(eval_cfg.num_threads)
    test = load_wind_split(data_dir, eval_cfg.split)
    results = {}
    for name, controller in (
        ("tracking", TrackingOnly()),
        ("observer", DisturbanceObserver(swarm_cfg.observer_cutoff_hz)),
        ("torchrl_sac", TorchRLController(actor)),
    ):
        ds = protocol.evaluate(controller, train_cfg, test, eval_cfg, name)
        results[name] = summary(ds, name)
        if name == "torchrl_sac" and args.out:
            protocol.write(ds, args.out)
            print(f"wrote {args.out}")
    conf = eval_cfg.confidence
    print(
        f"\nfrozen protocol: {eval_cfg.episodes} episodes in {test.num_fields} test fields, "
        f"n = {train_cfg.n}, k = {min(train_cfg.k, train_cfg.n - 1)}, "
        f"{train_cfg.episode_steps} steps; {100 * conf:.0f} % t-CI over test fields"
    )
    table = result_table(results, conf)
    print(f"{'method':<13} {'error (m)':>10} {'CI':>18} {'ratio to tracking':>18} {'CI':>16}")
    for name, r in table.items():
        (lo, hi), (rlo, rhi) = r["error_ci_m"], r["ratio_ci"]
        print(
            f"{name:<13} {r['error_m']:>10.4f}   [{lo:.4f}, {hi:.4f}] "
            f"{r['ratio_to_tracking']:>18.3f}   [{rlo:.3f}, {rhi:.3f}]"
        )
    if args.results:
        setup = {
            "command": " ".join(["python", "code/examples/torchrl_sac.py", *sys.argv[1:]]),
            "arguments": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "profile": config["profile"],
            "train_field_ids": [int(i) for i in winds.ids],
            "test_field_ids": [int(i) for i in test.ids],
            "episodes": eval_cfg.episodes,
            "n": train_cfg.n,
            "k": min(train_cfg.k, train_cfg.n - 1),
            "episode_steps": train_cfg.episode_steps,
            "confidence": conf,
            "ci": "t-interval over the test-field means (ratios per field)",
            "updates": updates,
            "training_wall_time_s": round(train_s, 1),
            "episode_returns": [round(r, 3) for r in returns],
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
            "load_average": [round(x, 2) for x in os.getloadavg()],
        }
        write_results(args.results, {**setup, "methods": table})
        print(f"wrote {args.results}")
    return 0


def result_table(results: dict[str, tuple[np.ndarray, np.ndarray]], conf: float) -> dict:
    """Per method: mean error over the test-field means (m), its t-CI, the ratio to tracking."""
    track = field_means(*results["tracking"])
    table = {}
    for name, (err, fields) in results.items():
        per_field = field_means(err, fields)
        ratio = per_field / track
        table[name] = {
            "error_m": float(per_field.mean()),
            "error_ci_m": list(t_interval(per_field, conf)),
            "ratio_to_tracking": float(ratio.mean()),
            "ratio_ci": list(t_interval(ratio, conf)),
        }
    return table


def write_results(path: Path, results: dict) -> None:
    """The JSON result file, atomically (a temporary file renamed into place)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
