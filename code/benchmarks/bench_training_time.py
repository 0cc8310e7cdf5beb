"""Training time of one default `full` model, old code against new: a measured projection.

    python code/benchmarks/bench_training_time.py            # about 1.5 min on free cores

A default training (``config/default.yaml``: n = 25, k = 12, 8 environments, 43 200
transitions of which 7 200 random, 9 002 updates of 32, a held-out evaluation of 4 x 900
steps every 7 200 transitions, one thread) is projected from its parts, each timed in CPU
seconds with the real ``train`` loop on synthetic winds of the default shape:

    900 random-action steps + 4 500 policy steps + 9 002 updates + 6 evaluations.

The random-step and policy-step rates come from two short ``train`` runs without updates
(200 steps each), the update from the benchmark update of ``bench_sac.py`` (the training
loop's function in the new code), the evaluation from ``heldout.position_error``. Old
(``--old-commit``, default 3642243, unpacked as in ``bench_sac.py``) and new alternate,
each in a fresh process, ``--repeats`` times; the table gives the medians.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
sys.path.insert(0, str(Path(__file__).resolve().parent))
from old_vs_new import OLD_COMMIT, REPO, old_tree  # noqa: E402

PARTS = {"random_step": 900, "policy_step": 4500, "update": 9002, "eval": 6}  # per model


def worker(root: str) -> dict[str, float]:
    """CPU seconds of each part with the code under ``root``."""
    sys.path[:0] = [f"{root}/code", f"{root}/code/benchmarks"]
    import time

    import bench_sac as bench  # the tree's own benchmark update
    import torch

    from windswarm.agents.registry import architecture, build_actor
    from windswarm.swarm.config import SwarmConfig
    from windswarm.training import heldout
    from windswarm.training.sac import SACConfig, train
    from windswarm.wind.sampler import WindBank

    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(0)
    bank = WindBank(3 * torch.randn(2, 606, 3, 64, 64, generator=g), 0.0, 0.1, 10.0, 10.0)
    swarm = SwarmConfig(n=25, k=12, episode_steps=900)
    base = dict(
        num_envs=8,
        batch_size=32,
        log_every=10**6,
        checkpoint_every=10**9,
        eval_every=0,
        num_threads=1,
        eval_split="test",
    )
    tmp = Path(tempfile.mkdtemp(prefix="bench_training_time_"))

    def cpu(f) -> float:
        c = time.process_time()
        f()
        return time.process_time() - c

    def run(name: str, **kw) -> None:
        cfg = SACConfig(total_timesteps=1600, **base, **kw)
        train(
            cfg,
            "full",
            swarm,
            tmp / f"{name}.pt",
            lambda s: bank,
            tmp / f"{name}.csv",
            log=lambda m: None,
        )

    out = {
        "random_step": cpu(lambda: run("a", learning_starts=10**9)) / 200,
        "policy_step": cpu(lambda: run("b", learning_starts=0, update_ratio=0.0)) / 200,
    }
    actor = build_actor(architecture("full", 7, "mean"))
    out["eval"] = cpu(lambda: heldout.position_error(actor, "full", swarm, bank, 4, 1))
    update = bench.make_update("full", 25, 12, 32)
    for _ in range(5):
        update()
    out["update"] = cpu(lambda: [update() for _ in range(200)]) / 200
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worker", metavar="ROOT", help=argparse.SUPPRESS)
    p.add_argument("--old-commit", default=OLD_COMMIT, help="the commit to compare against")
    p.add_argument("--repeats", type=int, default=2, help="old/new alternations")
    args = p.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker)), flush=True)
        return 0
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    roots = {"old": old_tree(args.old_commit), "new": REPO}
    runs: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
    for _ in range(args.repeats):
        for name, root in roots.items():
            res = subprocess.run(
                [sys.executable, __file__, "--worker", str(root)],
                check=True,
                capture_output=True,
                text=True,
                env={**os.environ, "PYTHONPATH": ""},
            )
            runs[name].append(json.loads(res.stdout.strip().splitlines()[-1]))
    med = {
        name: {key: statistics.median(r[key] for r in rs) for key in PARTS}
        for name, rs in runs.items()
    }
    print(f"old: commit {args.old_commit}; new: {REPO}; medians of {args.repeats}, CPU seconds")
    print(f"{'part':<12} {'count':>6} {'old each':>10} {'new each':>10} {'old total':>10} "
          f"{'new total':>10}")  # fmt: skip
    total = {"old": 0.0, "new": 0.0}
    for key, count in PARTS.items():
        o, n = med["old"][key], med["new"][key]
        total["old"] += count * o
        total["new"] += count * n
        print(f"{key:<12} {count:>6} {o:>10.4f} {n:>10.4f} {count * o:>10.1f} {count * n:>10.1f}")
    print(
        f"one default full model: old {total['old']:.0f} s, new {total['new']:.0f} s "
        f"(CPU, 1 thread), ratio {total['old'] / total['new']:.2f}x"
    )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
