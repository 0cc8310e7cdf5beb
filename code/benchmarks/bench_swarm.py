"""Benchmark of the swarm simulator: robot-steps per second of ``SwarmEnv.step``.

    python code/benchmarks/bench_swarm.py [--threads 1] [--steps 300]

For E x n in {1 x 25, 64 x 25, 16 x 100}, runs tracking-only steps in random wind
fields of the default profile's shape (64^2 grid, frames every 0.1 s, 60.5 s) and prints
robot-steps/s, once for the step alone and once with the kNN graph built as well (what
training pays; classical controllers never build it). Target: >= 2e6 robot-steps/s at
64 x 25 on 2 cores. One intra-op thread by default: these tensors are too small for
threads to pay off, and on a shared machine a second thread mostly waits.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import torch

from windswarm.swarm import SwarmConfig, SwarmEnv
from windswarm.wind import WindBank

SIZES = ((1, 25), (64, 25), (16, 100))


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    return f"{cpu}, {os.cpu_count()} logical cores, torch {torch.__version__}, " + (
        f"{torch.get_num_threads()} threads"
    )


def robot_steps_per_s(env: SwarmEnv, steps: int, graph: bool) -> tuple[float, float]:
    """Robot-steps per wall second and per CPU second of this process."""
    zeros = torch.zeros(env.num_envs, env.n, 2)
    env.reset()
    for _ in range(10):  # warm-up
        env.step(zeros)
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        obs, _, done, _ = env.step(zeros)
        if graph:
            obs.neighbors  # noqa: B018 - builds the kNN graph
        if done:
            env.reset()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    robot_steps = steps * env.num_envs * env.n
    return robot_steps / wall, robot_steps / cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--steps", type=int, default=300, help="timed steps per size")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"machine: {machine()}")

    g = torch.Generator().manual_seed(0)
    winds = WindBank(3 * torch.randn(4, 606, 3, 64, 64, generator=g), 0.0, 0.1, 10.0, 10.0)
    # per CPU second too: on a shared machine the wall-clock rate measures the neighbours
    print(f"load average: {os.getloadavg()[0]:.1f}")
    print(f"{'E x n':>9}  {'step only':>21}  {'step + kNN':>21}   robot-steps/s")
    print(f"{'':>9}  {'wall':>10} {'cpu':>10}  {'wall':>10} {'cpu':>10}")
    for num_envs, n in SIZES:
        env = SwarmEnv(SwarmConfig(n=n).with_noise("code"), winds, num_envs, seed=0)
        plain = robot_steps_per_s(env, args.steps, graph=False)
        with_graph = robot_steps_per_s(env, args.steps, graph=True)
        rates = " ".join(f"{r:>10.3g}" for r in plain) + "  "
        rates += " ".join(f"{r:>10.3g}" for r in with_graph)
        print(f"{num_envs:>4} x {n:<3}  {rates}")


if __name__ == "__main__":
    main()
