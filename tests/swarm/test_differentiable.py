"""DifferentiableSwarm is the simulator: same trajectories as SwarmEnv, and true gradients."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from swarm_banks import varying_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.differentiable import DifferentiableSwarm, episode_noise
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.layout import components_last
from windswarm.wind.sampler import WindBank

TOL = 1e-9  # float64 agreement asked of the copy (positions m, velocities m/s, ...)
STEPS = 40

CASES = {
    # the paper's prediction and sensors (the default profile)
    "paper": {},
    # the authors' prediction: the simulator's substeps from the previous true state
    "substep_true_state": {"prediction": "substep", "prediction_state": "true_state"},
    "paper_dynamic_pressure": {"pressure_model": "dynamic"},
    "substep_true_state_dynamic_code_noise": {
        "prediction": "substep",
        "prediction_state": "true_state",
        "pressure_model": "dynamic",
        "noise_position": 0.1,
        "noise_velocity": 0.1,
        "noise_pressure": 1.0,
    },
    "noise_free": {"noise_position": 0.0, "noise_velocity": 0.0, "noise_pressure": 0.0},
    # the rest of the switches: drag re-sampled each substep, l2 reward, 9 features, a circle
    "substep_drag_l2_prevcomp_circle": {
        "drag_update": "substep",
        "substeps": 4,
        "reward_norm": "l2",
        "reward_scale": 1000.0,
        "state_prev_compensation": True,
        "target": "circle",
    },
}


class RecordingEnv(SwarmEnv):
    """The simulator, keeping the float64 state it casts to the float32 features it hands out
    (its e, measured velocity and pressure, and the reward that follows from them)."""

    def _observe(self, e: np.ndarray):
        self.e64 = torch.from_numpy(components_last(e))  # (E, n, 4)
        self.measured64 = torch.from_numpy(components_last(self._measured))  # (E, n, 5)
        return super()._observe(e)


def _reward64(cfg: SwarmConfig, e: torch.Tensor) -> torch.Tensor:
    # the environment's reward of its float64 e (SwarmEnv.step): -scale ||beta (.) e||
    weighted = torch.tensor(cfg.reward_weights, dtype=torch.float64) * e
    if cfg.reward_norm == "l1":
        return -cfg.reward_scale * weighted.abs().sum(-1)
    return -cfg.reward_scale * weighted.pow(2).sum(-1).sqrt()


def _float32(bank: WindBank) -> WindBank:
    # the dataset's banks are float32 (WindBank.from_files)
    return WindBank(bank.data, bank.t0, bank.dt, bank.lx, bank.ly, dtype=torch.float32)


@pytest.mark.parametrize("bank_dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("case", list(CASES))
def test_trajectories_agree_with_the_environment(case, bank_dtype):
    cfg = SwarmConfig(episode_steps=STEPS, **CASES[case])
    winds = varying_bank(fields=3, seed=1)
    if bank_dtype == torch.float32:
        winds = _float32(winds)
    E, seed = 3, 11
    env = RecordingEnv(cfg, winds, E, seed=seed)
    obs = env.reset()
    sim = DifferentiableSwarm(cfg, winds, E)
    state = sim.reset(seed)
    assert torch.equal(sim.field_index, env.field_index)
    g = torch.Generator().manual_seed(5)
    worst = 0.0
    for step in range(STEPS):
        # actions up to 1.5 bounds: a third of them clip
        f_c = (3 * torch.rand(E, cfg.n, 2, generator=g, dtype=torch.float64) - 1.5) * (
            cfg.force_bound
        )
        obs, reward, _, info = env.step(f_c)
        state = sim.step(state, f_c)
        features64 = torch.cat([env.e64, env.measured64[..., 2:5]], dim=-1)
        pairs = {
            "position": (state.position, env.position),
            "velocity": (state.velocity, env.velocity),
            "measured": (state.measured, env.measured64),
            "drag": (state.drag, env.drag),
            "features": (state.features[..., :7], features64),
            "reward": (state.reward, _reward64(cfg, env.e64)),
            "position_error": (state.position_error, info["position_error"]),
            "compensation": (state.compensation, info["compensation"]),
        }
        for name, (ours, theirs) in pairs.items():
            diff = float((ours - theirs).abs().max())
            assert diff <= TOL, f"{case}, step {step}: {name} differs by {diff:.3g}"
            worst = max(worst, diff)
        # features and rewards leave the environment as float32: equal after the cast
        torch.testing.assert_close(state.features.float(), obs.features, rtol=2**-23, atol=0)
        torch.testing.assert_close(state.reward.float(), reward, rtol=2**-23, atol=1e-12)
    assert env.position.abs().max() > 0.5  # the teams did move through the field
    assert worst < TOL


def test_noise_is_the_environment_stream():
    cfg = SwarmConfig(episode_steps=70)  # more than one 64-step chunk of the stream
    noise = episode_noise(cfg, seed=3, env_ids=range(2, 4), steps=cfg.episode_steps)
    assert noise.shape == (71, 2, 25, 5)
    std = noise.reshape(-1, 5).std(0).numpy()
    np.testing.assert_allclose(std, [1e-3, 1e-3, 1e-3, 1e-3, 0.1], rtol=0.1)
    quiet = dataclasses.replace(cfg, noise_position=0.0, noise_velocity=0.0, noise_pressure=0.0)
    assert episode_noise(quiet, 3, range(2), 10) is None


def test_gradients_match_finite_differences():
    # d(sum of the final position error and rewards) / d(compensation) against central
    # differences; the wind enters through the drag, so its spatial slope is tested too
    # (a float64 bank: float32 nodes round the sampled values too coarsely for differences)
    cfg = SwarmConfig(n=9, k=4, episode_steps=8, pressure_model="dynamic")
    winds = varying_bank(fields=2, seed=2)
    sim = DifferentiableSwarm(cfg, winds, 2)
    g = torch.Generator().manual_seed(0)
    actions = 0.5 * cfg.force_bound * torch.randn(6, 2, 9, 2, generator=g, dtype=torch.float64)

    def objective(a: torch.Tensor) -> torch.Tensor:
        state = sim.reset(seed=4, fields=torch.tensor([0, 1]))
        total = torch.zeros((), dtype=torch.float64)
        for t in range(a.shape[0]):
            state = sim.step(state, a[t])
            total = total + state.reward.sum() + 10 * state.position_error.sum()
        return total

    a = actions.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(objective(a), a)
    assert grad.abs().max() > 0
    h = 1e-6
    for index in [(0, 0, 0, 0), (0, 1, 4, 1), (2, 0, 7, 1), (5, 1, 3, 0)]:
        plus, minus = actions.clone(), actions.clone()
        plus[index] += h
        minus[index] -= h
        fd = (objective(plus) - objective(minus)) / (2 * h)
        assert abs(float(fd) - float(grad[index])) <= 1e-4 * max(1.0, abs(float(fd))), index
    # an action beyond the bound is clipped: no gradient through it
    clipped = actions.clone()
    clipped[0, 0, 0, 0] = 3 * cfg.force_bound
    a = clipped.requires_grad_(True)
    (grad,) = torch.autograd.grad(objective(a), a)
    assert grad[0, 0, 0, 0] == 0


def test_the_wind_gradient_is_the_interpolant_slope():
    # a field linear in x between the nodes: du/dx is its slope, whatever the cell
    cfg = SwarmConfig(n=4, k=3, episode_steps=5)
    data = torch.zeros(1, 62, 3, 16, 16, dtype=torch.float64)
    x = torch.arange(16, dtype=torch.float64)
    data[0, :, 0] = 0.3 * torch.minimum(x, 15 - x)[None, None, :]  # tent along x, m/s
    winds = WindBank(data, 0.0, 1.0, 10.0, 10.0, dtype=torch.float32)
    sim = DifferentiableSwarm(cfg, winds, 1)
    sim.reset(seed=0)
    # grid x = 2.08, 13.12, 4.8, 9.6 cells (either side of the ridge at 7.5) and 15.84,
    # the cell across the periodic seam, where both nodes hold 0
    points = [[1.3, 2.0], [8.2, 4.0], [3.0, 6.1], [6.0, 1.0], [9.9, 3.0]]
    xy = torch.tensor([points], dtype=torch.float64)
    xy.requires_grad_(True)
    u = sim._sample(0.5, xy)[..., 0]
    (grad,) = torch.autograd.grad(u.sum(), xy)
    slope = 0.3 / (10.0 / 16)  # m/s per m
    expected = torch.tensor([slope, -slope, slope, -slope, 0.0], dtype=torch.float64)
    torch.testing.assert_close(grad[0, :, 0], expected, rtol=1e-6, atol=1e-9)  # float32 nodes
    assert grad[0, :, 1].abs().max() == 0
    exact = winds.sample(torch.tensor([0]), 0.5, xy.detach())[..., 0].double()
    assert torch.equal(u.detach(), exact)  # the value is the bank's own
