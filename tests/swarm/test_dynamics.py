"""Drag and the substep integrator."""

from __future__ import annotations

import math

import pytest
import torch
from swarm_banks import uniform_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.dynamics import drag_force, euler_held, euler_substep
from windswarm.swarm.env import SwarmEnv

RHO, CD, AREA = 1.184, 0.47, math.pi * 0.1**2


def test_drag_on_a_uniform_wind_equals_the_formula():
    cfg = SwarmConfig(noise_position=0, noise_velocity=0, noise_pressure=0)
    env = SwarmEnv(cfg, uniform_bank(4.0, -3.0), num_envs=2, seed=0)
    env.reset()
    # |w| = 5 m/s on robots at rest: f = 0.5 rho Cd A |w| w
    expected = 0.5 * RHO * CD * AREA * 5.0 * torch.tensor([4.0, -3.0], dtype=torch.float64)
    torch.testing.assert_close(env.drag, expected.expand(2, 25, 2))
    # and of the wind relative to a moving robot
    v = torch.tensor([1.0, 1.0], dtype=torch.float64)
    rel = torch.tensor([4.0, -3.0], dtype=torch.float64) - v
    got = drag_force(rel, cfg.drag_factor)
    torch.testing.assert_close(got, 0.5 * RHO * CD * AREA * rel.norm() * rel)


@pytest.mark.parametrize("substeps", [1, 2, 10])
def test_held_closed_form_equals_the_substep_loop(substeps):
    g = torch.Generator().manual_seed(substeps)
    r, v, a = torch.randn(3, 5, 2, generator=g, dtype=torch.float64)
    r_ref, v_ref = r, v
    for _ in range(substeps):
        r_ref, v_ref = euler_substep(r_ref, v_ref, a, 0.1 / substeps)
    r_new, v_new = euler_held(r, v, a, 0.1, substeps)
    torch.testing.assert_close(r_new, r_ref, rtol=0, atol=1e-14)
    torch.testing.assert_close(v_new, v_ref, rtol=0, atol=1e-14)
    # forward Euler: position moves with the old velocity, so one substep ignores a
    if substeps == 1:
        torch.testing.assert_close(r_new, r + 0.1 * v, rtol=0, atol=0)
