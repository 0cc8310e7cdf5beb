"""The estimators beyond the observer are what they say (windswarm.swarm.estimators)."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from swarm_banks import uniform_bank, varying_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import DisturbanceObserver, TrackingOnly, make_controller
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.estimators import (
    DecodedTracking,
    ExtrapolatingObserver,
    FusedObserver,
    LowPassObserver,
    ResidualController,
)

QUIET = SwarmConfig(noise_position=0.0, noise_velocity=0.0, noise_pressure=0.0, episode_steps=120)
NOISY = SwarmConfig(episode_steps=120).with_noise("mid")
NAMES = ("residual", "decoded_tracking", "extrapolating", "lowpass_observer", "fused_observer")


def _run(env: SwarmEnv, controller, steps: int, seed: int = 0):
    """Outputs of ``controller`` and the env's info of each step."""
    obs = env.reset(seed=seed)
    controller.reset(env)
    outputs, infos = [], []
    for _ in range(steps):
        outputs.append(controller(obs))
        obs, _, _, info = env.step(outputs[-1])
        infos.append(info)
    return outputs, infos


def _same_outputs(cfg: SwarmConfig, a, b, steps: int = 80) -> None:
    """Both controllers give bitwise the same forces on the same (noisy) episodes."""
    out_a, _ = _run(SwarmEnv(cfg, varying_bank(), 2, seed=5), a, steps)
    out_b, _ = _run(SwarmEnv(cfg, varying_bank(), 2, seed=5), b, steps)
    for t, (x, y) in enumerate(zip(out_a, out_b, strict=True)):
        assert torch.equal(x, y), f"step {t}"
    assert max(float(x.abs().max()) for x in out_a) > 0.01  # the wind does push


def test_residual_feeds_back_minus_g_times_the_last_steps_residual():
    env = SwarmEnv(QUIET, varying_bank(), 2, seed=1)
    outputs, infos = _run(env, ResidualController(0.6), 60)
    for t in range(1, 60):
        eps = infos[t - 1]["compensation"] + infos[t - 1]["drag"]  # f_c + f_drag, N
        torch.testing.assert_close(outputs[t].double(), -0.6 * eps, atol=2e-5, rtol=1e-5)


@pytest.mark.parametrize("gain", [0.5, 0.9])
def test_residual_leaves_one_over_one_plus_g_of_a_steady_drag(gain):
    env = SwarmEnv(dataclasses.replace(QUIET, episode_steps=400), uniform_bank(4.0, 3.0), 1, 2)
    error = {}
    for name, controller in (("tracking", TrackingOnly()), ("residual", ResidualController(gain))):
        _, infos = _run(env, controller, 400)
        error[name] = float(infos[-1]["position_error"].mean())
    assert error["residual"] / error["tracking"] == pytest.approx(1 / (1 + gain), rel=1e-3)


def test_residual_gain_outside_the_stable_range_is_refused():
    with pytest.raises(ValueError, match=r"residual gain g = 1.0: must be in \[0, 1\)"):
        ResidualController(1.0)


def test_decoded_tracking_reads_the_last_tracking_force_off_the_state():
    cfg = dataclasses.replace(QUIET, target="circle")  # u_tt != 0
    env = SwarmEnv(cfg, varying_bank(), 2, seed=3)
    controller = DecodedTracking(0.5, 1.0, 0.0)
    obs = env.reset()
    controller.reset(env)
    for _ in range(40):
        obs, _, _, info = env.step(controller(obs))
        controller(obs)
        assert float(info["tracking"].abs().max()) > 0.01
        torch.testing.assert_close(
            controller.tracking_hat.double(), info["tracking"], atol=1e-4, rtol=1e-4
        )

    # the substep prediction leaves u_tt out of e_r: nothing to decode
    env = SwarmEnv(dataclasses.replace(cfg, prediction="substep"), varying_bank(), 1, seed=3)
    env.reset()
    obs, *_ = env.step(torch.zeros(1, 25, 2))
    controller.reset(env)
    controller(obs)
    assert float(controller.tracking_hat.abs().max()) == 0


def test_decoded_tracking_without_h_and_q_is_the_residual_controller_exactly():
    _same_outputs(NOISY, DecodedTracking(0.7, 0.0, 0.0), ResidualController(0.7))


def test_decoded_tracking_damps_with_minus_q_m_v():
    env = SwarmEnv(SwarmConfig(episode_steps=20), varying_bank(), 1, seed=4)  # paper noise
    obs = env.reset()
    for _ in range(5):
        obs, *_ = env.step(torch.zeros(1, 25, 2))
    a, b = DecodedTracking(0.5, 1.0, 0.0), DecodedTracking(0.5, 1.0, 2.0)
    a.reset(env)
    b.reset(env)
    expected = a(obs) - 2.0 * env.cfg.mass * obs.features[..., 4:6]
    assert float(expected.abs().max()) < env.force_bound  # within the bound: no clipping
    torch.testing.assert_close(b(obs), expected.clamp(-env.force_bound, env.force_bound))


def test_extrapolation_with_zero_gain_is_the_observer_exactly():
    _same_outputs(NOISY, ExtrapolatingObserver(0.0), DisturbanceObserver())


def test_extrapolating_observer_compensates_d_plus_kappa_times_its_change():
    env = SwarmEnv(QUIET, varying_bank(), 2, seed=6)
    kappa = 0.8
    outputs, infos = _run(env, ExtrapolatingObserver(kappa), 60)
    assert float(outputs[1].abs().max()) > 0  # the first estimate: not extrapolated
    torch.testing.assert_close(outputs[1].double(), -infos[0]["drag"], atol=1e-5, rtol=1e-5)
    for t in range(2, 60):
        d, d_prev = infos[t - 1]["drag"], infos[t - 2]["drag"]  # observed one step late
        expected = -(d + kappa * (d - d_prev))
        torch.testing.assert_close(outputs[t].double(), expected, atol=2e-5, rtol=1e-5)


def test_extrapolation_removes_most_of_the_observers_lag_without_noise():
    errors = {}
    for name, controller in (
        ("observer", DisturbanceObserver()),
        ("extra", ExtrapolatingObserver(1.0)),
    ):
        _, infos = _run(SwarmEnv(QUIET, varying_bank(), 3, seed=7), controller, 120)
        errors[name] = float(torch.stack([i["position_error"] for i in infos[20:]]).mean())
    assert errors["extra"] < 0.3 * errors["observer"]


def test_low_pass_observer_is_the_observer_with_its_cutoff():
    _same_outputs(NOISY, LowPassObserver(1.5), DisturbanceObserver(1.5))
    with pytest.raises(ValueError, match="cut-off = 0.0 Hz: must be > 0"):
        LowPassObserver(0.0)


def test_fused_observer_with_zero_neighbour_weight_is_the_observer_exactly():
    _same_outputs(NOISY, FusedObserver(0.0, 0.8), DisturbanceObserver())


def test_fused_observer_weights_the_neighbours_estimates_by_distance():
    env = SwarmEnv(NOISY, varying_bank(), 2, seed=8)
    fused = FusedObserver(0.5, 1.2, neighbors=4)
    obs = env.reset()
    fused.reset(env)
    for _ in range(10):
        obs, *_ = env.step(fused(obs))
    out = fused(obs).double()
    own = fused.estimate.double()  # every robot's own one-step estimate
    for e, i in ((0, 0), (1, 12), (1, 24)):
        num, den = own[e, i].clone(), 1.0
        for j in obs.neighbors[e, i, :4].tolist():
            d2 = float(((obs.positions[e, j] - obs.positions[e, i]).double() ** 2).sum())
            w = 0.5 * torch.exp(torch.tensor(-d2 / 1.2**2, dtype=torch.float64))
            num, den = num + w * own[e, j], den + w
        expected = (-num / den).clamp(-env.force_bound, env.force_bound)
        torch.testing.assert_close(out[e, i], expected, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_zero_wind_gives_zero_compensation(name):
    env = SwarmEnv(QUIET, uniform_bank(0.0, 0.0), 2, seed=9)
    outputs, _ = _run(env, make_controller(dataclasses.replace(QUIET, controller=name)), 30)
    assert all(float(f.abs().max()) == 0 for f in outputs)


@pytest.mark.parametrize("name", NAMES)
def test_compensation_stays_within_the_bound(name):
    # a 30 m/s wind drags with 4 times the bound; mid noise on top
    cfg = dataclasses.replace(NOISY, controller=name)
    env = SwarmEnv(cfg, uniform_bank(30.0, -30.0), 1, seed=10)
    outputs, _ = _run(env, make_controller(cfg), 40)
    assert max(float(f.abs().max()) for f in outputs) <= env.force_bound * (1 + 1e-6)
    assert max(float(f.abs().max()) for f in outputs) >= 0.99 * env.force_bound  # saturates
