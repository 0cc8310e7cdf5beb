"""Wind banks with known fields for the swarm tests (real WindBank instances, no mocks)."""

from __future__ import annotations

import torch

from windswarm.wind.sampler import WindBank

L = 10.0  # domain side, m
FRAMES = 62  # 1 s frames: episode window [0, 61] s
GRID = 16


def uniform_bank(u: float, v: float, p: float = 0.0, fields: int = 1) -> WindBank:
    """Wind (u, v) m/s and pressure p Pa everywhere and always."""
    data = torch.zeros(fields, FRAMES, 3, GRID, GRID, dtype=torch.float64)
    data[:, :, 0], data[:, :, 1], data[:, :, 2] = u, v, p
    return WindBank(data, 0.0, 1.0, L, L, dtype=torch.float64)


def varying_bank(fields: int = 3, seed: int = 0) -> WindBank:
    """Smooth random fields, different per field and changing in time (up to ~5 m/s)."""
    g = torch.Generator().manual_seed(seed)
    x = torch.arange(GRID, dtype=torch.float64) * (2 * torch.pi / GRID)
    yy, xx = torch.meshgrid(x, x, indexing="ij")
    t = torch.arange(FRAMES, dtype=torch.float64)[:, None, None]
    data = torch.zeros(fields, FRAMES, 3, GRID, GRID, dtype=torch.float64)
    for f in range(fields):
        a, b, c, w = torch.rand(4, generator=g, dtype=torch.float64)
        data[f, :, 0] = 3 * torch.sin(yy + a * 6 + 0.3 * w * t) + 1.0
        data[f, :, 1] = 2 * torch.cos(xx + b * 6 - 0.2 * t) - 0.5
        data[f, :, 2] = 10 * torch.sin(xx + yy + c * 6 + 0.1 * t)
    return WindBank(data, 0.0, 1.0, L, L, dtype=torch.float64)
