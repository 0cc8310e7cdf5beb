"""SAC update throughput at n = 25, old code against new, side by side.

    python code/benchmarks/bench_sac.py                 # about 2.5 min on free cores
    python code/benchmarks/bench_sac.py --old-commit 3642243 --threads 2 1 --repeats 3

One update is :meth:`windswarm.training.sac.SACLearner.update`, the function the training
loop calls, on a replay batch of team graphs (n = 25, k = 12, F = 7) drawn by
:meth:`ReplayBuffer.sample`: the critic step (target actor and both target critics
without gradients, both critics forward and backward), the actor step (actor forward and
backward through both critics, which need input gradients only), the temperature step and
the Polyak update of the target critics.

The old code is commit ``--old-commit`` (default 3642243, the commit before the speed-up),
unpacked with ``git archive`` into a folder beside this checkout's temporary files; its
update is its own ``bench_sac.make_update`` (that commit's copy of its training loop's
update, without the loop's per-update finiteness checks and ``.item()`` calls, so the old
figure is if anything flattering). Old and new run in two worker processes that stay up;
the cases and repeats alternate between them (old, new, old, new, ...) so that both see
the same load, and the table gives the median over repeats and the ratio new / old.

Reports updates/s, node-samples/s (updates x batch x n), and for the new code the FLOP/s
reached (matmul FLOPs of forward and backward counted by ``torch.utils.flop_counter``)
against the machine's nominal fp32 peak,

    cores x clock x SIMD lanes (16 with AVX-512, 8 with AVX2) x 2 (FMA) x FMA units (2)

with the clock from ``/proc/cpuinfo`` (the larger of cpu MHz and BogoMIPS / 2).

OpenMP threads that spin while they wait collapse when the cores are shared, so
``OMP_WAIT_POLICY=PASSIVE`` is set unless the environment sets it; ``windswarm train``
does the same.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch starts OpenMP

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from old_vs_new import OLD_COMMIT, REPO, Worker, old_tree  # noqa: E402


def machine() -> dict[str, object]:
    """CPU model, cores, SIMD width and clock, from /proc/cpuinfo (Linux)."""
    info = {"model name": platform.processor() or "unknown", "flags": "", "bogomips": "0"}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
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


# ---------------------------------------------------------------- worker (one per code tree)


def make_update(model: str, n: int, k: int, batch: int, seed: int = 0):
    """A closure doing one SAC update of the code on ``sys.path`` on a filled buffer."""
    import torch

    from windswarm.training import sac

    if not hasattr(sac, "SACLearner"):  # the old code: its benchmark's copy of its update
        import bench_sac as old_bench

        return old_bench.make_update(model, n, k, batch, seed)
    from windswarm.agents.registry import architecture
    from windswarm.swarm.rng import make_generator
    from windswarm.training.buffer import ReplayBuffer

    torch.manual_seed(seed)
    rng = make_generator(seed, "cpu")
    arch = architecture(model, 7)
    learner = sac.SACLearner.build(arch, sac.SACConfig(batch_size=batch), "cpu")
    E = 4 * batch
    rb = ReplayBuffer(E, n, k, 7)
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
    count = [0]

    def update() -> None:
        count[0] += 1
        learner.update(rb.sample(batch, rng), rng, count[0], 0)

    return update


def worker(root: str) -> None:
    """Answer JSON requests on stdin, one line each, with timings of this tree's update."""
    sys.path[:0] = [f"{root}/code", f"{root}/code/benchmarks"]
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    import windswarm

    updates = {}
    print(json.dumps({"ready": windswarm.__file__}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        torch.set_num_threads(req["threads"])
        key = (req["model"], req["batch"])
        if key not in updates:
            updates[key] = make_update(req["model"], req["n"], req["k"], req["batch"])
            for _ in range(5):
                updates[key]()
        update = updates[key]
        flops = 0
        if req.get("flops"):
            with FlopCounterMode(display=False) as counter:
                update()
            flops = counter.get_total_flops()
        update()
        count, t0, c0 = 0, time.perf_counter(), time.process_time()
        while time.perf_counter() - t0 < req["seconds"]:
            update()
            count += 1
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(
            json.dumps(
                {"updates_per_s": count / wall, "cpu_ms": 1e3 * cpu / max(count, 1), "flops": flops}
            ),
            flush=True,
        )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worker", metavar="ROOT", help=argparse.SUPPRESS)
    p.add_argument("--old-commit", default=OLD_COMMIT, help="the commit to compare against")
    p.add_argument("--models", nargs="+", default=["full", "mlp_base"])
    p.add_argument("--n", type=int, default=25)
    p.add_argument("--k", type=int, default=12)
    p.add_argument(
        "--batches",
        type=int,
        nargs="+",
        default=[32, 204],
        help="team graphs per update (32: the default profile; 204 = 1024 // sqrt(25))",
    )
    p.add_argument("--threads", type=int, nargs="+", default=[2, 1])
    p.add_argument("--repeats", type=int, default=3, help="old/new alternations per case")
    p.add_argument("--seconds", type=float, default=1.2, help="timed duration per repeat")
    args = p.parse_args(argv)
    if args.worker:
        worker(args.worker)
        return 0

    m = machine()
    print(
        f"machine: {m['cpu']}, {m['cores']} cores available, {m['lanes_fp32']} fp32 lanes, "
        f"FMA {m['fma']}, {m['ghz']:.2f} GHz; {platform.python_implementation()} "
        f"{platform.python_version()}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}"
    )
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    old = Worker(__file__, str(old_tree(args.old_commit)))
    new = Worker(__file__, str(REPO))
    print(f"old: commit {args.old_commit} ({old.module}); new: {new.module}")
    print(
        f"medians of {args.repeats} alternating repeats of {args.seconds:g} s; "
        f"n = {args.n}, k = {args.k}"
    )
    print(
        f"{'model':<9} {'batch':>5} {'thr':>3}  {'old upd/s':>9} {'new upd/s':>9} {'ratio':>6}  "
        f"{'old cpu-ms':>10} {'new cpu-ms':>10} {'ratio':>6}  {'new node-samples/s':>18} "
        f"{'GFLOP/s':>7} {'% peak':>6}"
    )
    try:
        for threads in args.threads:
            for model in args.models:
                for batch in args.batches:
                    req = dict(model=model, batch=batch, n=args.n, k=args.k, threads=threads)
                    runs = {"old": [], "new": []}
                    flops = new.ask(**req, seconds=0.0, flops=True)["flops"]
                    old.ask(**req, seconds=0.0)  # build and warm up before timing
                    for _ in range(args.repeats):
                        for name, w in (("old", old), ("new", new)):
                            runs[name].append(w.ask(**req, seconds=args.seconds))
                    o, nw = (
                        {
                            key: statistics.median(r[key] for r in runs[name])
                            for key in ("updates_per_s", "cpu_ms")
                        }
                        for name in ("old", "new")
                    )
                    gflops = nw["updates_per_s"] * flops / 1e9
                    ups, ms = (o["updates_per_s"], nw["updates_per_s"]), (o["cpu_ms"], nw["cpu_ms"])
                    print(
                        f"{model:<9} {batch:>5} {threads:>3}  {ups[0]:>9.1f} {ups[1]:>9.1f} "
                        f"{ups[1] / ups[0]:>5.2f}x  {ms[0]:>10.2f} {ms[1]:>10.2f} "
                        f"{ms[0] / ms[1]:>5.2f}x  {ups[1] * batch * args.n:>18,.0f} "
                        f"{gflops:>7.1f} {100 * gflops / peak_gflops(m, threads):>6.1f}",
                        flush=True,
                    )
    finally:
        old.close()
        new.close()
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
