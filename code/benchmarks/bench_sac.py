"""SAC update throughput at n = 25 (``python code/benchmarks/bench_sac.py``).

One update = the critic step (target actor + both target critics without gradients, both
critics forward and backward), the actor step (actor forward and backward through both
critics, which need input gradients only), the temperature step and the Polyak update of
the target critics, on a replay batch of team graphs (n = 25, k = 12, F = 7), exactly as
in :mod:`windswarm.training.sac`. Reports updates/s, node-samples/s (updates x batch x n),
the FLOP/s reached (matmul FLOPs of forward and backward counted by
``torch.utils.flop_counter``) and the machine's fp32 peak, estimated as

    cores x clock x SIMD lanes (16 with AVX-512, 8 with AVX2) x 2 (FMA) x FMA units (2)

with the clock from ``/proc/cpuinfo`` (BogoMIPS / 2 under a hypervisor, which is the
TSC rate; turbo clocks are higher, so the peak is a nominal one).

OpenMP threads that spin while they wait collapse when the cores are shared (0.8
instead of 8 updates/s with two busy neighbours here), so ``OMP_WAIT_POLICY=PASSIVE`` is
set unless the environment sets it; ``windswarm train`` does the same.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch starts OpenMP

import argparse  # noqa: E402
import copy  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402
from torch.utils.flop_counter import FlopCounterMode  # noqa: E402

from windswarm.agents.registry import architecture, build_actor, build_critic  # noqa: E402
from windswarm.training.buffer import ReplayBuffer  # noqa: E402


def machine() -> dict[str, object]:
    """CPU model, cores, SIMD width and clock, from /proc/cpuinfo (Linux)."""
    info = {"model name": platform.processor() or "unknown", "flags": "", "bogomips": "0"}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                info.setdefault(key.strip(), value.strip())
                if key.strip() in ("model name", "flags", "bogomips", "cpu MHz"):
                    info[key.strip()] = value.strip()
    except OSError:
        pass
    flags = set(info["flags"].split())
    lanes = 16 if "avx512f" in flags else 8 if "avx2" in flags else 4
    mhz = float(info.get("cpu MHz", 0) or 0)
    ghz = max(mhz / 1e3, float(info["bogomips"]) / 2e3)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "cpu": info["model name"],
        "cores": cores,
        "lanes_fp32": lanes,
        "fma": "fma" in flags,
        "ghz": ghz,
    }


def peak_gflops(m: dict[str, object], threads: int) -> float:
    """Nominal fp32 peak of ``threads`` cores, GFLOP/s (2 FMA units per core assumed)."""
    return threads * m["ghz"] * m["lanes_fp32"] * (2 if m["fma"] else 1) * 2


def make_update(model: str, n: int, k: int, batch: int, seed: int = 0):
    """A closure doing one SAC update on a filled replay buffer, as the training loop does."""
    torch.manual_seed(seed)
    rng = torch.Generator().manual_seed(seed)
    arch = architecture(model, 7)
    actor, qf1, qf2 = build_actor(arch), build_critic(arch), build_critic(arch)
    qf1_target, qf2_target = copy.deepcopy(qf1), copy.deepcopy(qf2)
    q_optimizer = torch.optim.Adam([*qf1.parameters(), *qf2.parameters()], lr=1e-3)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=1e-3)
    log_alpha = torch.tensor(math.log(0.1), requires_grad=True)
    a_optimizer = torch.optim.Adam([log_alpha], lr=1e-3)
    rb = ReplayBuffer(4 * batch, n, k, 7)
    E = 4 * batch
    nbr = torch.stack([torch.randperm(n, generator=rng)[:k] for _ in range(E * n)]).view(E, n, k)
    rb.add(
        obs=torch.randn(E, n, 7),
        neighbors=nbr,
        rel_sum=torch.randn(E, n, 2),
        actions=torch.rand(E, n, 2) * 2 - 1,
        rewards=-torch.rand(E, n),
        next_obs=torch.randn(E, n, 7),
        next_neighbors=nbr,
        next_rel_sum=torch.randn(E, n, 2),
    )

    def update() -> None:
        alpha = log_alpha.exp().item()
        data = rb.sample(batch, rng)
        with torch.no_grad():
            next_a, next_log_pi, _ = actor.get_action(data.next_obs, data.next_graph, rng)
            min_q = torch.min(
                qf1_target(data.next_obs, next_a, data.next_graph),
                qf2_target(data.next_obs, next_a, data.next_graph),
            )
            next_q_value = data.rewards + 0.95 * (min_q - alpha * next_log_pi)
        qf_loss = F.mse_loss(qf1(data.obs, data.actions, data.graph), next_q_value) + F.mse_loss(
            qf2(data.obs, data.actions, data.graph), next_q_value
        )
        q_optimizer.zero_grad()
        qf_loss.backward()
        q_optimizer.step()
        pi, log_pi, _ = actor.get_action(data.obs, data.graph, rng)
        min_qf_pi = torch.min(qf1(data.obs, pi, data.graph), qf2(data.obs, pi, data.graph))
        actor_loss = (alpha * log_pi - min_qf_pi).mean()
        actor_optimizer.zero_grad()
        actor_loss.backward(inputs=list(actor.parameters()))
        actor_optimizer.step()
        alpha_loss = (-log_alpha.exp() * (log_pi.detach() - 2.0)).mean()
        a_optimizer.zero_grad()
        alpha_loss.backward()
        a_optimizer.step()
        with torch.no_grad():
            for p, tp in zip(
                [*qf1.parameters(), *qf2.parameters()],
                [*qf1_target.parameters(), *qf2_target.parameters()],
                strict=True,
            ):
                tp.lerp_(p, 0.005)

    return update


def bench(model: str, n: int, k: int, batch: int, threads: int, seconds: float) -> dict:
    torch.set_num_threads(threads)
    update = make_update(model, n, k, batch)
    for _ in range(3):
        update()
    with FlopCounterMode(display=False) as counter:
        update()
    flops = counter.get_total_flops()
    count, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        update()
        count += 1
    elapsed = time.perf_counter() - t0
    ups = count / elapsed
    return {
        "model": model,
        "batch": batch,
        "updates_per_s": ups,
        "node_samples_per_s": ups * batch * n,
        "gflop_per_update": flops / 1e9,
        "gflops": ups * flops / 1e9,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--models", nargs="+", default=["full", "mlp_base"])
    p.add_argument("--n", type=int, default=25)
    p.add_argument("--k", type=int, default=12)
    p.add_argument(
        "--batches",
        type=int,
        nargs="+",
        default=[204, 32],
        help="team graphs per update (204 = 1024 // sqrt(25), code-as-run)",
    )
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seconds", type=float, default=10.0, help="timed duration per case")
    args = p.parse_args(argv)
    m = machine()
    peak = peak_gflops(m, args.threads)
    print(
        f"machine: {m['cpu']}, {m['cores']} cores available, {m['lanes_fp32']} fp32 lanes, "
        f"FMA {m['fma']}, {m['ghz']:.2f} GHz; {platform.python_implementation()} "
        f"{platform.python_version()}, torch {torch.__version__}, {args.threads} threads, "
        f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    print(
        f"nominal fp32 peak of {args.threads} cores: {peak:.0f} GFLOP/s "
        "(cores x GHz x lanes x 2 FMA x 2 units)"
    )
    print(
        f"{'model':<11} {'batch':>5} {'updates/s':>9} {'node-samples/s':>14} "
        f"{'GFLOP/upd':>9} {'GFLOP/s':>8} {'% peak':>6}"
    )
    for model in args.models:
        for batch in args.batches:
            r = bench(model, args.n, args.k, batch, args.threads, args.seconds)
            print(
                f"{model:<11} {batch:>5} {r['updates_per_s']:>9.1f} "
                f"{r['node_samples_per_s']:>14,.0f} {r['gflop_per_update']:>9.3f} "
                f"{r['gflops']:>8.1f} {100 * r['gflops'] / peak:>6.1f}"
            )
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
