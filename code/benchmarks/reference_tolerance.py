"""Measure what moves a shipped checkpoint's per-episode error (the reference tolerance).

    python code/benchmarks/reference_tolerance.py [--config config/default.yaml]
        [--checkpoint checkpoints/full/seed0.pt --other checkpoints/full/seed1.pt]
        [--field 6] [--hardware-file /path/to/regenerated_wind.nc]

Runs the protocol's episodes of one test field (the ``S`` starts of that field) with the
shipped checkpoint and prints, for each case, the largest relative and absolute change of
an episode's mean position error against the baseline (every episode alone, batch 1, the
recorded field; one torch thread, as ``evaluation.num_threads`` fixes), and whether
:func:`windswarm.evaluation.reference.within` accepts it:

- ``batched``: the same episodes inside one batch of the protocol's size (BLAS blocking);
- ``wind 1e-6``: u and v plus Gaussian noise of 1e-6 m/s rms, the size of the
  other-hardware deviation measured on regenerated default fields (up to 9.5e-7 m/s at
  60 s, issue 9); with ``--hardware-file``, the regenerated file itself as well;
- ``wind 1e-3``: 1e-3 m/s rms noise, 1000 times that: still accepted (measured 1.4e-5
  relative), since an episode's error averages the wind over robots and steps; telling
  flows apart is the wind fingerprint's job (``windswarm verify``), the reference
  tolerance tells checkpoints, code and protocols apart;
- ``other seed``: another training seed's checkpoint: must be refused.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from windswarm.agents.registry import get_spec
from windswarm.config import load_config, section
from windswarm.evaluation.protocol import EvalConfig, episode_seed, protocol_swarm
from windswarm.evaluation.reference import ATOL, RTOL, within
from windswarm.swarm import SwarmConfig, SwarmEnv, rollout
from windswarm.swarm.winds import split_field_ids
from windswarm.training.checkpoint import load_controller
from windswarm.wind import WindBank
from windswarm.wind.dataset import field_path


def episodes_of(field_id: int, cfg: EvalConfig, test_ids: list[int]) -> list[int]:
    f = test_ids.index(field_id)
    return list(range(f, cfg.episodes, len(test_ids)))


def run(controller, swarm, bank, seed, episodes, batched=False) -> np.ndarray:
    """Mean position error (m) of each episode, run alone or in one batch."""
    if batched:
        # the protocol's batch holds environments 0 .. max: run them all in this field
        env = SwarmEnv(swarm, bank, max(episodes) + 1, seed, first_env=0)
        fields = torch.zeros(max(episodes) + 1, dtype=torch.long)
        record = rollout(env, controller, fields=fields)
        errors = record["position_error"].mean(("robot", "time")).values
        return errors[episodes]
    out = []
    for e in episodes:
        env = SwarmEnv(swarm, bank, 1, seed, first_env=e)
        record = rollout(env, controller, fields=torch.zeros(1, dtype=torch.long))
        out.append(float(record["position_error"].mean()))
    return np.array(out)


def noisy(bank: WindBank, rms: float, seed: int = 0) -> WindBank:
    g = torch.Generator().manual_seed(seed)
    data = bank.data.clone()
    noise = torch.randn(data[:, :, :2].shape, generator=g, dtype=torch.float64) * rms
    data[:, :, :2] += noise.to(data.dtype)
    return WindBank(data, bank.t0, bank.dt, bank.lx, bank.ly, ids=bank.ids)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/default.yaml")
    p.add_argument("--checkpoint", default="checkpoints/full/seed0.pt")
    p.add_argument("--other", default="checkpoints/full/seed1.pt")
    p.add_argument("--field", type=int, help="test field id (default: the first)")
    p.add_argument("--hardware-file", help="the field regenerated on emulated other hardware")
    args = p.parse_args()

    config = load_config(args.config)
    cfg = section(config, "evaluation", EvalConfig)
    data_dir = config["wind_dir"]
    test_ids = split_field_ids(data_dir, "test")
    field_id = args.field if args.field is not None else test_ids[0]
    episodes = episodes_of(field_id, cfg, test_ids)
    controller = load_controller(args.checkpoint)
    swarm = protocol_swarm(
        section(config, "swarm", SwarmConfig), cfg, get_spec(controller.name).prev_compensation
    )
    seed = episode_seed(cfg.seed)
    bank = WindBank.from_files([field_path(field_id, data_dir)])
    torch.set_num_threads(1)
    started = time.perf_counter()
    base = run(controller, swarm, bank, seed, episodes)
    print(f"field {field_id}, episodes {episodes}, baseline errors (m): {np.round(base, 7)}")
    print(f"tolerance: {RTOL:g} relative + {ATOL:g} m")

    cases = {"batched": lambda: run(controller, swarm, bank, seed, episodes, batched=True)}

    cases["wind 1e-6"] = lambda: run(controller, swarm, noisy(bank, 1e-6), seed, episodes)
    if args.hardware_file:
        other_bank = WindBank.from_files([args.hardware_file])
        cases["hardware file"] = lambda: run(controller, swarm, other_bank, seed, episodes)
    cases["wind 1e-3"] = lambda: run(controller, swarm, noisy(bank, 1e-3), seed, episodes)
    other = load_controller(args.other)
    cases["other seed"] = lambda: run(other, swarm, bank, seed, episodes)

    print("| case | max relative change | max absolute change (m) | accepted |")
    print("|---|---|---|---|")
    for name, fn in cases.items():
        errors = fn()
        rel = np.max(np.abs(errors - base) / np.abs(base))
        absolute = np.max(np.abs(errors - base))
        accepted = all(within(a, b) for a, b in zip(errors, base, strict=True))
        print(f"| {name} | {rel:.2e} | {absolute:.2e} | {'yes' if accepted else 'no'} |")
    print(f"({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
