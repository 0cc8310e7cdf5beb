"""Drag and the substep integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from swarm_banks import uniform_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.dynamics import drag_force, euler_held, euler_substep, sqrt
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


def test_drag_of_host_arrays_component_first_has_the_tensor_bits():
    # the simulator's (2, E, n) host arrays give the bits of the (E, n, 2) tensor formula
    g = torch.Generator().manual_seed(7)
    rel = 5 * torch.randn(16, 25, 2, generator=g, dtype=torch.float64)
    want = drag_force(rel, 0.0219)
    host = drag_force(np.ascontiguousarray(rel.numpy().transpose(2, 0, 1)), 0.0219, axis=0)
    assert isinstance(host, np.ndarray)
    assert np.array_equal(host.transpose(1, 2, 0), want.numpy())


def test_sqrt_of_host_arrays_rounds_as_torch():
    # NumPy's square root is correctly rounded and torch's vectorised one is not always;
    # the simulator's is torch's, so that its numbers stay those of the torch code
    x = torch.rand(4096, generator=torch.Generator().manual_seed(8), dtype=torch.float64)
    assert np.array_equal(sqrt(x.numpy()), torch.sqrt(x).numpy())
    assert torch.equal(sqrt(x), torch.sqrt(x))
