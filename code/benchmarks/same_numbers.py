"""Same seed, same numbers: the old code and the new, compared bit for bit.

    python code/benchmarks/same_numbers.py               # about 2 min on free cores
    python code/benchmarks/same_numbers.py --against code/benchmarks/same_numbers.json

Two checks, each run once with the code of ``--old-commit`` (default 3642243, unpacked as
in ``bench_sac.py``) and once with this checkout, each in its own process; or, with
``--against``, once with this checkout against the digests recorded in a JSON file
(``--save`` writes this checkout's). ``same_numbers.json`` holds the digests of the kNN
graph's total order (distance, then index); with the old order of ties (``torch.topk``'s)
the simulator's "no noise" case differs, where the lattice at each reset has equal
distances (runs/default/benchmarks/same_numbers_knn_order.txt).

- **Training.** Trains ``full`` and ``mlp_base`` (n = 25, k = 12) and ``residual_dob`` and
  ``full_prevcomp`` (n = 9, k = 8) for 2 400 transitions of 8 environments (960 updates of
  32, held-out evaluations every 960 transitions) on synthetic cellular winds, and prints
  the SHA-256 of the five networks' weights and of the training curves (the timing columns
  left out).
- **Simulator.** Runs 2 episodes of 120 steps of 5 environments under random compensation
  forces in random winds for each of 12 configurations (n = 9 to 100 and every switch of
  the simulator), and prints the SHA-256 of everything a step hands out: observation
  features, positions, tracking errors, the kNN graph, rewards, the forces and position
  errors of ``info`` and the privileged state.

Exit status 1 if any digest differs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from old_vs_new import OLD_COMMIT, REPO, old_tree  # noqa: E402

CASES = (("full", 25, 12), ("mlp_base", 25, 12), ("residual_dob", 9, 8), ("full_prevcomp", 9, 8))
SIM_CASES = {
    "default": {},
    "n = 9, k = 8": {"n": 9, "k": 8},
    "n = 100": {"n": 100, "spacing": 0.5},
    "drag per substep": {"drag_update": "substep"},
    "substep prediction": {"prediction": "substep"},
    "true-state prediction": {"prediction_state": "true_state"},
    "previous f_c in s_i": {"state_prev_compensation": True},
    "l2 reward, scaled": {"reward_norm": "l2", "reward_scale": 0.5},
    "dynamic pressure": {"pressure_model": "dynamic"},
    "line target": {"target": "line"},
    "circle target": {"target": "circle"},
    "no noise": {"noise_position": 0.0, "noise_velocity": 0.0, "noise_pressure": 0.0},
}


def simulator_digests() -> dict[str, str]:
    """SHA-256 (16 hex digits) of every output of a few random-force episodes per case."""
    import hashlib

    import torch

    from windswarm.swarm.config import SwarmConfig
    from windswarm.swarm.env import SwarmEnv
    from windswarm.wind.sampler import WindBank

    winds = WindBank(
        3 * torch.randn(3, 40, 3, 32, 32, generator=torch.Generator().manual_seed(0)),
        0.0,
        0.25,
        10.0,
        10.0,
    )
    out = {}
    for name, switches in SIM_CASES.items():
        cfg = SwarmConfig(**{"episode_steps": 120, **switches})
        env = SwarmEnv(cfg, winds, 5, seed=3)
        forces = torch.Generator().manual_seed(1)
        h = hashlib.sha256()

        def add(*tensors: torch.Tensor, h=h) -> None:
            for t in tensors:
                h.update(str(t.dtype).encode())
                h.update(t.detach().cpu().contiguous().numpy().tobytes())

        def add_obs(obs, env=env) -> None:
            add(obs.features, obs.positions, obs.tracking_error, obs.neighbors, obs.rel_pos)
            add(env.position, env.velocity, env.wind, env.drag)

        for _ in range(2):
            add_obs(env.reset())
            done = False
            while not done:
                f_c = 20 * (2 * torch.rand(5, cfg.n, 2, generator=forces) - 1)
                obs, reward, done, info = env.step(f_c)
                add_obs(obs)
                add(reward, env.target_position, env.target_velocity, *info.values())
        out[name] = h.hexdigest()[:16]
    return out


def worker(root: str, out: str) -> dict[str, dict[str, str]]:
    sys.path.insert(0, f"{root}/code")
    import csv
    import hashlib

    import numpy as np
    import torch

    from windswarm.swarm.config import SwarmConfig
    from windswarm.training.sac import SACConfig, train
    from windswarm.wind.sampler import WindBank

    torch.set_num_threads(1)

    def bank(seed: int, nx: int = 16, frames: int = 9, t_end: float = 20.0) -> WindBank:
        # divergence-free cellular flows plus a uniform drift (tests/training/conftest.py)
        rs = np.random.default_rng(seed)
        x = np.arange(nx) * 10.0 / nx
        X, Y = np.meshgrid(x, x)
        k = 2 * np.pi / 10.0
        data = np.zeros((3, frames, 3, nx, nx), np.float32)
        for f in range(3):
            drift = rs.uniform(-3, 3, 2)
            for t in range(frames):
                px, py = rs.uniform(0, 2 * np.pi, 2)
                u = 3 * np.sin(k * X + px) * np.cos(k * Y + py) + drift[0]
                v = -3 * np.cos(k * X + px) * np.sin(k * Y + py) + drift[1]
                data[f, t] = np.stack([u, v, 0.5 * 1.184 * (u**2 + v**2)])
        return WindBank(data, t0=0.0, dt=t_end / (frames - 1), lx=10.0, ly=10.0)

    banks = {"train": bank(0), "test": bank(1)}
    result = {}
    for model, n, k in CASES:
        swarm = SwarmConfig(n=n, k=k, episode_steps=60)
        cfg = SACConfig(
            total_timesteps=2400,
            num_envs=8,
            learning_starts=480,
            batch_size=32,
            update_ratio=0.25,
            log_every=480,
            checkpoint_every=10**6,
            eval_every=960,
            eval_envs=2,
            eval_split="test",
        )
        path = Path(out) / f"{model}.pt"
        train(cfg, model, swarm, path, banks.get, path.with_suffix(".csv"), log=lambda m: None)
        state = torch.load(path, weights_only=False)["state"]
        h = hashlib.sha256()
        for net in ("actor", "qf1", "qf2", "qf1_target", "qf2_target"):
            for key, value in sorted(state[net].items()):
                h.update(key.encode())
                h.update(value.numpy().tobytes())
        with path.with_suffix(".csv").open(newline="") as f:
            rows = list(csv.DictReader(f))
        keep = [c for c in rows[0] if c != "charts/sps" and "per_s" not in c]
        curves = hashlib.sha256(repr([[r[c] for c in keep] for r in rows]).encode())
        result[model] = {"weights": h.hexdigest()[:16], "curves": curves.hexdigest()[:16]}
    return {"training": result, "simulator": simulator_digests()}


def run_worker(root: Path, name: str) -> dict[str, dict[str, str]]:
    """The digests of the code tree ``root``, computed in a process of its own."""
    import tempfile

    out = tempfile.mkdtemp(prefix=f"same_numbers_{name}_")
    res = subprocess.run(
        [sys.executable, __file__, "--worker", str(root), out],
        check=True,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": ""},
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worker", nargs=2, metavar=("ROOT", "OUT"), help=argparse.SUPPRESS)
    p.add_argument("--old-commit", default=OLD_COMMIT, help="the commit to compare against")
    p.add_argument("--against", type=Path, help="compare with the digests of this JSON file")
    p.add_argument("--save", type=Path, help="write this checkout's digests to this JSON file")
    args = p.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(*args.worker)), flush=True)
        return 0

    digests = {"new": run_worker(REPO, "new")}
    if args.against:
        digests["old"] = json.loads(args.against.read_text())
        print(f"old: {args.against}; new: {REPO}")
    else:
        digests["old"] = run_worker(old_tree(args.old_commit), "old")
        print(f"old: commit {args.old_commit}; new: {REPO}")
    if args.save:
        args.save.write_text(json.dumps(digests["new"], indent=2) + "\n")
    same = True
    print(f"{'model':<14} {'old weights':>16} {'new weights':>16} {'old curves':>16} "
          f"{'new curves':>16}  same")  # fmt: skip
    for model, _, _ in CASES:
        o, n = digests["old"]["training"][model], digests["new"]["training"][model]
        ok = o == n
        same &= ok
        print(
            f"{model:<14} {o['weights']:>16} {n['weights']:>16} {o['curves']:>16} "
            f"{n['curves']:>16}  {'yes' if ok else 'NO'}"
        )
    print(f"{'simulator case':<22} {'old outputs':>16} {'new outputs':>16}  same")
    for case in SIM_CASES:
        o, n = digests["old"]["simulator"][case], digests["new"]["simulator"][case]
        same &= o == n
        print(f"{case:<22} {o:>16} {n:>16}  {'yes' if o == n else 'NO'}")
    print("identical" if same else "DIFFERENT")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
