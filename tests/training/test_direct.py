"""Direct policy optimisation: the linear policy's embedding, CMA-ES, and that both
optimisers lower their objective on a small real problem."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from windswarm.agents.registry import architecture, build_actor
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import TrackingOnly
from windswarm.training.direct import (
    CMAES,
    DirectConfig,
    LinearController,
    LinearPolicy,
    embed_linear,
    optimise,
    select,
    validate,
    validation_seed,
)
from windswarm.wind.sampler import WindBank


def _uniform_bank(u: float, v: float, fields: int = 2) -> WindBank:
    # steady uniform wind: the best compensation is the constant -drag
    data = torch.zeros(fields, 20, 3, 8, 8)  # 19 s of 1 s frames
    data[:, :, 0], data[:, :, 1] = u, v
    return WindBank(data, 0.0, 1.0, 10.0, 10.0)


def test_the_linear_policy_embeds_exactly_as_a_base_mlp_actor():
    template = build_actor(architecture("mlp_base", 7))
    g = torch.Generator().manual_seed(0)
    loc, scale = torch.randn(7, generator=g), torch.rand(7, generator=g) + 0.5
    policy = LinearPolicy(loc, scale)
    with torch.no_grad():
        policy.weight.copy_(torch.randn(2, 7, generator=g))
        policy.bias.copy_(torch.randn(2, generator=g))
    actor = embed_linear(policy, template)
    x = 3 * torch.randn(4, 25, 7, generator=g)
    with torch.no_grad():
        mean, _ = actor(x, None)
        torch.testing.assert_close(torch.tanh(mean), policy(x), rtol=1e-5, atol=1e-6)
    assert torch.tanh(mean).abs().max() > 0.5  # not a trivially small action


def test_cmaes_minimises_a_rotated_ellipsoid():
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    scales = np.logspace(0, 2, 6)

    def cost(x: np.ndarray) -> float:
        return float(np.sum((scales * (q @ (x - 1.0))) ** 2))

    es = CMAES(np.zeros(6), 0.5, 12, np.random.default_rng(1))
    for _ in range(250):
        x = es.ask()
        es.tell(x, np.array([cost(c) for c in x]))
    assert cost(es.mean) < 1e-8 < cost(np.zeros(6))


def test_config_refuses_bad_choices():
    with pytest.raises(ValueError, match="--policy 'gcnn'"):
        DirectConfig(policy="gcnn")
    with pytest.raises(ValueError, match="linear policy only"):
        DirectConfig(policy="full", method="cmaes")
    with pytest.raises(ValueError, match="--window 0"):
        DirectConfig(window=0)
    assert DirectConfig(policy="mlp_base").init == "checkpoints/mlp_base/seed0.pt"


@pytest.mark.parametrize("method", ["apg", "cmaes"])
def test_direct_optimisation_lowers_the_position_error_in_steady_wind(method):
    # 4 robots, 11 s episodes in a steady 6 m/s wind: tracking only sits at drag / (m kp)
    cfg = SwarmConfig(n=4, k=3, episode_steps=165)
    train, val = _uniform_bank(6.0, -2.0), _uniform_bank(5.0, -3.0, fields=1)
    dcfg = DirectConfig(
        policy="linear",
        objective="position",
        method=method,
        episodes=4 if method == "apg" else 10,
        num_envs=2,
        window=30,
        popsize=8,
        val_every=2,
        val_starts=1,
    )
    snapshots = optimise(dcfg, cfg, train)
    assert [snap["batch"] for snap in snapshots] == list(range(0, dcfg.episodes + 1, 2))
    policy, history, _ = select(dcfg, cfg, snapshots, val)
    tracking = validate(TrackingOnly(), cfg, val, 1, validation_seed(0))["position"]
    start, final = history[0]["val_position_m"], min(r["val_position_m"] for r in history)
    assert start == pytest.approx(tracking, rel=1e-6)  # W = 0, b = 0 is tracking only
    assert final < 0.7 * tracking
    # the selected policy is the best validated one, as a controller of the real simulator
    again = validate(LinearController(policy), cfg, val, 1, seed=3)  # other episodes
    assert again["position"] < 0.7 * tracking
    assert len(history) == 1 + dcfg.episodes // dcfg.val_every


def test_apg_on_the_reward_improves_the_shipped_base_mlp_on_its_own_reward():
    cfg = SwarmConfig(n=4, k=3, episode_steps=60)
    train, val = _uniform_bank(6.0, -2.0), _uniform_bank(5.0, -3.0, fields=1)
    dcfg = DirectConfig(
        policy="mlp_base", objective="reward", episodes=2, num_envs=2, val_every=1, val_starts=1
    )
    dcfg = dataclasses.replace(dcfg, lr=1e-3)
    _, history, _ = select(dcfg, cfg, optimise(dcfg, cfg, train), val)
    rewards = [r["val_reward"] for r in history]
    assert len(rewards) == 3 and max(rewards[1:]) > rewards[0]
