"""The SAC update's equations against numbers worked out by hand.

The networks are real, with the output layer set to a constant (zero weights, a chosen
bias), so every Q value is known: the soft Bellman target, the critic losses, the sign of
the temperature step and the Polyak average then have closed forms.
"""

import math

import pytest
import torch

from windswarm.agents.registry import architecture
from windswarm.swarm.rng import make_generator
from windswarm.training.buffer import ReplayBuffer
from windswarm.training.sac import SACConfig, SACLearner

N, K, B = 4, 3, 8


def _constant(net: torch.nn.Module, value: float) -> None:
    """Make a critic output ``value`` for every input."""
    with torch.no_grad():
        net.decoder[-1].weight.zero_()
        net.decoder[-1].bias.fill_(value)


def _batch(reward: float = -1.0):
    g = torch.Generator().manual_seed(3)
    E = 2 * B
    rb = ReplayBuffer(E, N, K, 7)
    nbr = torch.stack([torch.randperm(N, generator=g)[:K] for _ in range(E * N)]).view(E, N, K)
    rb.add(
        obs=torch.randn(E, N, 7, generator=g),
        neighbors=nbr,
        rel_sum=torch.randn(E, N, 2, generator=g),
        actions=torch.rand(E, N, 2, generator=g) * 2 - 1,
        rewards=torch.full((E, N), reward),
        next_obs=torch.randn(E, N, 7, generator=g),
        next_neighbors=nbr,
        next_rel_sum=torch.randn(E, N, 2, generator=g),
    )
    return rb.sample(B, make_generator(4))


def _learner(model: str = "full", **kw) -> SACLearner:
    torch.manual_seed(0)
    cfg = SACConfig(**{"gamma": 0.5, "tau": 0.25, "alpha": 0.1, **kw})
    return SACLearner.build(architecture(model, 7, "mean"), cfg, "cpu")


def _log_pis(learner: SACLearner, data, rng: torch.Generator):
    """log pi of the two policy samples the update draws, from a copy of its generator."""
    g = torch.Generator().set_state(rng.get_state())
    with torch.no_grad():
        next_log_pi = learner.actor.get_action(data.next_obs, data.next_graph, g)[1]
        log_pi = learner.actor.get_action(data.obs, data.graph, g)[1]
    return next_log_pi, log_pi


@pytest.mark.parametrize("q1_target, q2_target", [(2.0, 3.0), (3.0, 2.0)])
def test_target_value_and_critic_losses(q1_target, q2_target):
    learner = _learner(autotune=False)
    for net, value in ((learner.qf1_target, q1_target), (learner.qf2_target, q2_target)):
        _constant(net, value)
    _constant(learner.qf1, 0.5)
    _constant(learner.qf2, -1.5)
    data, rng = _batch(reward=-1.0), make_generator(7)
    next_log_pi, _ = _log_pis(learner, data, rng)
    out = learner.update(data, rng, updates=1, step=0)
    # y = r + gamma (min(Q1', Q2') - alpha log pi(a' | s')), with min(2, 3) = 2 either way
    y = -1.0 + 0.5 * (2.0 - 0.1 * next_log_pi)
    assert out["losses/qf1_loss"].item() == pytest.approx(((0.5 - y) ** 2).mean().item(), 1e-6)
    assert out["losses/qf2_loss"].item() == pytest.approx(((-1.5 - y) ** 2).mean().item(), 1e-6)
    assert out["losses/qf1_values"].item() == pytest.approx(0.5)
    # without the entropy term the target is -1 + 0.5 * 2 = 0, so the losses are 0.25 and 2.25
    assert out["losses/qf_loss"].item() == pytest.approx(
        (out["losses/qf1_loss"] + out["losses/qf2_loss"]).item() / 2
    )
    learner = _learner(autotune=False, alpha=1e-30)
    for net, value in ((learner.qf1_target, q1_target), (learner.qf2_target, q2_target)):
        _constant(net, value)
    _constant(learner.qf1, 0.5)
    _constant(learner.qf2, -1.5)
    out = learner.update(_batch(reward=-1.0), make_generator(7), updates=1, step=0)
    assert out["losses/qf1_loss"].item() == pytest.approx(0.25, abs=1e-6)
    assert out["losses/qf2_loss"].item() == pytest.approx(2.25, abs=1e-6)


@pytest.mark.parametrize("target_entropy, direction", [(100.0, +1), (-100.0, -1)])
def test_temperature_rises_when_entropy_is_below_target_and_falls_above(target_entropy, direction):
    # alpha_loss = -alpha (log pi + H_target): its gradient in log alpha is
    # -alpha (E[log pi] + H_target), so entropy -E[log pi] below H_target raises alpha.
    # Adam's first step moves a parameter by exactly lr against its gradient's sign.
    learner = _learner(target_entropy=target_entropy, q_lr=1e-3)
    data, rng = _batch(), make_generator(7)
    _, log_pi = _log_pis(learner, data, rng)
    out = learner.update(data, rng, updates=1, step=0)
    expected_loss = -0.1 * (log_pi.mean().item() + target_entropy)
    assert out["losses/alpha_loss"].item() == pytest.approx(expected_loss, rel=1e-5)
    assert learner.log_alpha.item() == pytest.approx(math.log(0.1) + direction * 1e-3, abs=1e-6)
    assert out["losses/alpha"].item() == pytest.approx(math.exp(math.log(0.1) + direction * 1e-3))


def test_polyak_average_of_the_target_critics_on_its_schedule():
    # q_lr = 0 keeps the online critics where they are, so target' = 0.75 t + 0.25 p exactly
    learner = _learner(q_lr=0.0, target_network_frequency=2)
    with torch.no_grad():
        for online, target in (
            (learner.qf1, learner.qf1_target),
            (learner.qf2, learner.qf2_target),
        ):
            for p in online.parameters():
                p.fill_(0.01)
            for p in target.parameters():
                p.fill_(1.0)
    data, rng = _batch(), make_generator(7)
    learner.update(data, rng, updates=1, step=0)  # 1 % 2 != 0: no soft update yet
    for p in [*learner.qf1_target.parameters(), *learner.qf2_target.parameters()]:
        assert torch.equal(p, torch.ones_like(p))
    learner.update(data, rng, updates=2, step=0)
    for online in (learner.qf1, learner.qf2):
        for p in online.parameters():
            assert torch.equal(p, torch.full_like(p, 0.01))
    for p in [*learner.qf1_target.parameters(), *learner.qf2_target.parameters()]:
        assert torch.allclose(p, torch.full_like(p, 0.75 * 1.0 + 0.25 * 0.01), rtol=0, atol=1e-6)


def test_actor_and_temperature_steps_follow_policy_frequency():
    learner = _learner(policy_frequency=2)
    data, rng = _batch(), make_generator(7)
    before = [p.detach().clone() for p in learner.actor.parameters()]
    out = learner.update(data, rng, updates=1, step=0)
    assert "losses/actor_loss" not in out and "losses/alpha_loss" not in out
    assert all(torch.equal(a, b) for a, b in zip(before, learner.actor.parameters(), strict=True))
    out = learner.update(data, rng, updates=2, step=0)
    assert "losses/actor_loss" in out and "losses/alpha_loss" in out
    assert not all(
        torch.equal(a, b) for a, b in zip(before, learner.actor.parameters(), strict=True)
    )
