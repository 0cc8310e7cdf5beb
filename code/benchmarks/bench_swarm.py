"""Swarm simulator throughput, old code against new, side by side.

    python code/benchmarks/bench_swarm.py                 # about 1 min on free cores
    python code/benchmarks/bench_swarm.py --old-commit 3642243 --threads 1 --repeats 5

For E x n in {1 x 25, 64 x 25, 16 x 100}, runs tracking-only steps (zero compensation,
the ``code`` sensor noise) in random wind fields of the default profile's shape (64^2
grid, frames every 0.1 s, 60.5 s) and reports robot-steps per second, once for the step
alone and once with the kNN graph built as well (what training pays; classical
controllers never build it).

The old code is commit ``--old-commit`` (default 3642243), unpacked with ``git archive``
(see ``bench_sac.py``). Old and new run in two worker processes that stay up, and the
repeats alternate between them (old, new, old, new, ...) so both see the same load; the
table gives medians over repeats of the wall-clock rate and of the rate per CPU second
of the worker (on a shared machine the wall-clock rate measures the neighbours too), and
the ratios new / old. One intra-op thread by default: these tensors are too small for
threads to pay off.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from old_vs_new import OLD_COMMIT, REPO, Worker, old_tree  # noqa: E402

SIZES = ((1, 25), (64, 25), (16, 100))


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    return f"{cpu}, {os.cpu_count()} logical cores, Python {platform.python_version()}"


def worker(root: str, threads: int) -> None:
    """Answer JSON requests on stdin with the robot-step rates of this tree's simulator."""
    sys.path.insert(0, f"{root}/code")
    import torch

    import windswarm
    from windswarm.swarm import SwarmConfig, SwarmEnv
    from windswarm.wind import WindBank

    torch.set_num_threads(threads)
    g = torch.Generator().manual_seed(0)
    winds = WindBank(3 * torch.randn(4, 606, 3, 64, 64, generator=g), 0.0, 0.1, 10.0, 10.0)
    envs = {}
    print(json.dumps({"ready": windswarm.__file__, "torch": torch.__version__}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        key = (req["num_envs"], req["n"])
        if key not in envs:
            cfg = SwarmConfig(n=req["n"]).with_noise("code")
            envs[key] = SwarmEnv(cfg, winds, req["num_envs"], seed=0)
        env = envs[key]
        zeros = torch.zeros(env.num_envs, env.n, 2)
        env.reset()
        for _ in range(10):  # warm-up
            env.step(zeros)
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(req["steps"]):
            obs, _, done, _ = env.step(zeros)
            if req["graph"]:
                obs.neighbors  # noqa: B018 - builds the kNN graph
            if done:
                env.reset()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        robot_steps = req["steps"] * env.num_envs * env.n
        print(json.dumps({"wall": robot_steps / wall, "cpu": robot_steps / cpu}), flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worker", metavar="ROOT", help=argparse.SUPPRESS)
    parser.add_argument("--old-commit", default=OLD_COMMIT, help="the commit to compare against")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--steps", type=int, default=200, help="timed steps per repeat")
    parser.add_argument("--repeats", type=int, default=3, help="old/new alternations per case")
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.worker, args.threads)
        return 0

    print(f"machine: {machine()}, {args.threads} intra-op thread(s)")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    threads = ("--threads", str(args.threads))
    old = Worker(__file__, str(old_tree(args.old_commit)), *threads)
    new = Worker(__file__, str(REPO), *threads)
    torch_version = new.ready["torch"]
    print(f"old: commit {args.old_commit} ({old.module}); new: {new.module}; torch {torch_version}")
    print(f"medians of {args.repeats} alternating repeats of {args.steps} steps; M robot-steps/s")
    print(
        f"{'E x n':>9} {'graph':>6}  {'old wall':>8} {'new wall':>8} {'ratio':>6}  "
        f"{'old cpu':>8} {'new cpu':>8} {'ratio':>6}"
    )
    try:
        for num_envs, n in SIZES:
            for graph in (False, True):
                req = dict(num_envs=num_envs, n=n, steps=args.steps, graph=graph)
                runs = {"old": [], "new": []}
                for _ in range(args.repeats):
                    for name, w in (("old", old), ("new", new)):
                        runs[name].append(w.ask(**req))
                o, nw = (
                    {
                        key: statistics.median(r[key] for r in runs[name]) / 1e6
                        for key in ("wall", "cpu")
                    }
                    for name in ("old", "new")
                )
                print(
                    f"{num_envs:>4} x {n:<3} {'kNN' if graph else 'step':>6}  "
                    f"{o['wall']:>8.3f} {nw['wall']:>8.3f} {nw['wall'] / o['wall']:>5.2f}x  "
                    f"{o['cpu']:>8.3f} {nw['cpu']:>8.3f} {nw['cpu'] / o['cpu']:>5.2f}x",
                    flush=True,
                )
    finally:
        old.close()
        new.close()
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
