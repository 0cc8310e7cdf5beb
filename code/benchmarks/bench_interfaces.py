"""Benchmark of the RL-library adapters: their steps/s against ``SwarmEnv`` directly.

    python code/benchmarks/bench_interfaces.py [--threads 1] [--steps 300] [--rounds 5]

In one process, in interleaved rounds (so that a neighbour's load hits every variant
alike), steps with zero compensation:

- ``SwarmEnv``: ``env.step(f)`` and the kNN graph built (what a graph policy needs), and
  the step alone;
- ``SwarmTorchRLEnv``: ``env.step_and_maybe_reset(td)`` (what TorchRL's collectors call),
  with the graph and privileged keys (the default), and with neither;
- ``SwarmParallelEnv`` (one team, E = 1): ``env.step(actions)`` with a dict of NumPy
  actions, against ``SwarmEnv`` with E = 1.

Winds: random fields of the default profile's shape (64^2, frames every 0.1 s, 60.5 s);
robots: the paper's n = 25, k = 12. Prints the median over rounds of team-steps/s per
wall and per CPU second of this process, and each adapter's overhead: the ratio of its
time per step to that of the ``SwarmEnv`` loop that computes the same quantities, in wall
time and in CPU time (the one to read on a loaded machine).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch

from windswarm.interfaces import SwarmParallelEnv, SwarmTorchRLEnv
from windswarm.swarm import SwarmConfig, SwarmEnv
from windswarm.wind import WindBank


def timed(loop: Callable[[int], None], steps: int) -> tuple[float, float]:
    """(wall s, CPU s) of ``loop(steps)`` after a 10-step warm-up."""
    loop(10)
    wall, cpu = time.perf_counter(), time.process_time()
    loop(steps)
    return time.perf_counter() - wall, time.process_time() - cpu


def swarm_loop(env: SwarmEnv, graph: bool) -> Callable[[int], None]:
    zeros = torch.zeros(env.num_envs, env.n, 2)
    env.reset()

    def loop(steps: int) -> None:
        for _ in range(steps):
            obs, _, done, _ = env.step(zeros)
            if graph:
                obs.neighbors  # noqa: B018 - builds the kNN graph
            if done:
                env.reset()

    return loop


def torchrl_loop(env: SwarmTorchRLEnv) -> Callable[[int], None]:
    zeros = torch.zeros(*env.batch_size, env.n, 2)
    state = {"td": env.reset()}

    def loop(steps: int) -> None:
        td = state["td"]
        for _ in range(steps):
            td.set(("robots", "action"), zeros)
            _, td = env.step_and_maybe_reset(td)
        state["td"] = td

    return loop


def pettingzoo_loop(env: SwarmParallelEnv) -> Callable[[int], None]:
    zeros = {a: np.zeros(2, np.float32) for a in env.possible_agents}
    env.reset()

    def loop(steps: int) -> None:
        for _ in range(steps):
            env.step(zeros)
            if not env.agents:
                env.reset()

    return loop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--steps", type=int, default=300, help="timed steps per variant and round")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    import tensordict
    import torchrl

    print(
        f"torch {torch.__version__}, torchrl {torchrl.__version__}, "
        f"tensordict {tensordict.__version__}, {torch.get_num_threads()} thread(s), "
        f"{os.cpu_count()} logical cores"
    )
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    g = torch.Generator().manual_seed(0)
    winds = WindBank(3 * torch.randn(4, 606, 3, 64, 64, generator=g), 0.0, 0.1, 10.0, 10.0)
    cfg = SwarmConfig(n=25, k=12)

    for num_envs in (1, 64):
        # name -> (loop, name of the SwarmEnv loop it is compared with)
        variants: dict[str, tuple[Callable[[int], None], str | None]] = {
            "SwarmEnv step + kNN": (swarm_loop(SwarmEnv(cfg, winds, num_envs, 0), True), None),
            "SwarmEnv step only": (swarm_loop(SwarmEnv(cfg, winds, num_envs, 0), False), None),
            "TorchRL, graph + privileged": (
                torchrl_loop(SwarmTorchRLEnv(cfg, winds, num_envs, 0)),
                "SwarmEnv step + kNN",
            ),
            "TorchRL, no graph, no privileged": (
                torchrl_loop(
                    SwarmTorchRLEnv(cfg, winds, num_envs, 0, graph=False, privileged=False)
                ),
                "SwarmEnv step only",
            ),
        }
        if num_envs == 1:
            variants["PettingZoo (features only)"] = (
                pettingzoo_loop(SwarmParallelEnv(cfg, winds, 0)),
                "SwarmEnv step only",
            )
        times: dict[str, list[tuple[float, float]]] = {name: [] for name in variants}
        for _ in range(args.rounds):
            for name, (loop, _) in variants.items():
                times[name].append(timed(loop, args.steps))
        print(
            f"\nE = {num_envs} team(s) of n = {cfg.n} robots, "
            f"{args.steps} steps x {args.rounds} rounds"
        )
        print(
            f"{'variant':<34} {'team-steps/s':>13} {'per CPU s':>10} {'us/step':>9} "
            f"{'overhead':>9} {'(CPU)':>7}"
        )
        median = {
            name: (statistics.median(w for w, _ in t), statistics.median(c for _, c in t))
            for name, t in times.items()
        }
        for name, (_, base) in variants.items():
            wall, cpu = median[name]
            rate, rate_cpu = num_envs * args.steps / wall, num_envs * args.steps / cpu
            ratio = f"{wall / median[base][0]:.2f}x" if base else "base"
            ratio_cpu = f"{cpu / median[base][1]:.2f}x" if base else "base"
            print(
                f"{name:<34} {rate:>13.4g} {rate_cpu:>10.4g} "
                f"{1e6 * wall / args.steps:>9.1f} {ratio:>9} {ratio_cpu:>7}"
            )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
