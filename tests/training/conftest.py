"""Small synthetic wind banks and configs, so that training tests run in seconds."""

import numpy as np
import pytest
import torch

from windswarm.swarm.config import SwarmConfig
from windswarm.training.sac import SACConfig
from windswarm.wind.sampler import WindBank

torch.set_num_threads(1)


def synthetic_bank(num_fields=3, nx=16, frames=5, t_end=10.0, amp=3.0, seed=0):
    """Divergence-free cellular flows (u = dpsi/dy, v = -dpsi/dx) plus a uniform drift."""
    rs = np.random.default_rng(seed)
    L = 10.0
    x = np.arange(nx) * L / nx
    X, Y = np.meshgrid(x, x)  # (ny, nx)
    k = 2 * np.pi / L
    data = np.zeros((num_fields, frames, 3, nx, nx), np.float32)
    for f in range(num_fields):
        drift = rs.uniform(-3, 3, 2)
        for t in range(frames):
            px, py = rs.uniform(0, 2 * np.pi, 2)
            u = amp * np.sin(k * X + px) * np.cos(k * Y + py) + drift[0]
            v = -amp * np.cos(k * X + px) * np.sin(k * Y + py) + drift[1]
            data[f, t] = np.stack([u, v, 0.5 * 1.184 * (u**2 + v**2)])
    return WindBank(data, t0=0.0, dt=t_end / (frames - 1), lx=L, ly=L)


@pytest.fixture(scope="session")
def winds():
    banks = {"train": synthetic_bank(seed=0), "val": synthetic_bank(seed=2)}
    banks["test"] = synthetic_bank(seed=1)
    return lambda split: banks[split]


@pytest.fixture
def swarm_cfg():
    # 2 x 2 team, 3 neighbours, 40-step (2.7 s) episodes
    return SwarmConfig(n=4, k=3, episode_steps=40)


@pytest.fixture
def sac_cfg():
    return SACConfig(
        total_timesteps=1280,
        num_envs=4,
        learning_starts=160,
        batch_size=16,
        update_ratio=0.5,
        log_every=160,
        checkpoint_every=480,
        eval_every=640,
        eval_envs=2,
    )
