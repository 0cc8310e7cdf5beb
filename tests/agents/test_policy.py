"""Actor and critics: the squashed Gaussian, bounds, separate critic heads, model sizes."""

import math

import pytest
import torch

from windswarm.agents.gcnn import make_graph
from windswarm.agents.policy import LOG_STD_MAX, LOG_STD_MIN, squashed_gaussian_log_prob
from windswarm.agents.registry import MODELS, architecture, build_actor, build_critic

torch.set_num_threads(1)


def _normal_cdf(z):
    return 0.5 * (1 + torch.erf(z / math.sqrt(2)))


def test_squashed_gaussian_log_prob_matches_numerical_density():
    # density of a = tanh(x), x ~ N(mu, sigma^2) per axis, by differencing the CDF of a:
    # P(a < t) = Phi((atanh(t) - mu) / sigma)
    mean = torch.tensor([0.3, -1.2], dtype=torch.float64)
    log_std = torch.tensor([-0.5, 0.4], dtype=torch.float64)
    std = log_std.exp()
    a = torch.linspace(-0.995, 0.995, 401, dtype=torch.float64)
    h = 1e-6
    cdf = lambda t: _normal_cdf((torch.atanh(t)[:, None] - mean) / std)  # noqa: E731
    numeric = ((cdf(a + h) - cdf(a - h)) / (2 * h)).prod(-1)  # independent axes
    x = torch.atanh(a)[:, None].expand(-1, 2)
    analytic = squashed_gaussian_log_prob(x, mean.expand(401, 2), log_std.expand(401, 2)).exp()
    torch.testing.assert_close(analytic, numeric, rtol=1e-6, atol=1e-9)
    # and a 1-D check that the density integrates to one over (-1, 1)
    t = torch.linspace(-1 + 1e-9, 1 - 1e-9, 200_001, dtype=torch.float64)
    xt = torch.atanh(t)[:, None]
    p = squashed_gaussian_log_prob(xt, mean[:1].expand(len(t), 1), log_std[:1].expand(len(t), 1))
    assert abs(torch.trapezoid(p.exp(), t).item() - 1.0) < 1e-4


def test_log_prob_is_finite_at_saturated_actions():
    x = torch.tensor([[30.0, -30.0]])
    lp = squashed_gaussian_log_prob(x, torch.zeros(1, 2), torch.zeros(1, 2))
    assert torch.isfinite(lp).all()


def _graph_batch(B=4, n=9, k=4, F=7, seed=0):
    g = torch.Generator().manual_seed(seed)
    neighbors = torch.stack([torch.randperm(n, generator=g)[:k] for _ in range(B * n)])
    neighbors = neighbors.view(B, n, k)
    rel_pos = torch.randn(B, n, k, 2, generator=g)
    obs = torch.randn(B, n, F, generator=g) * 100  # large inputs push the heads to extremes
    return obs, make_graph(neighbors, n, rel_pos=rel_pos)


def test_actor_outputs_lie_in_their_bounds():
    torch.manual_seed(0)
    actor = build_actor(architecture("full", 7))
    obs, graph = _graph_batch()
    mean, log_std = actor(obs, graph)
    assert log_std.min() >= LOG_STD_MIN and log_std.max() <= LOG_STD_MAX
    action, log_prob, mean_action = actor.get_action(obs, graph, torch.Generator().manual_seed(1))
    assert action.abs().max() <= 1 and log_prob.shape == obs.shape[:2]
    torch.testing.assert_close(mean_action, torch.tanh(mean))


def test_sampling_is_reproducible_with_a_generator():
    torch.manual_seed(0)
    actor = build_actor(architecture("full", 7))
    obs, graph = _graph_batch()
    a1 = actor.get_action(obs, graph, torch.Generator().manual_seed(3))[0]
    a2 = actor.get_action(obs, graph, torch.Generator().manual_seed(3))[0]
    a3 = actor.get_action(obs, graph, torch.Generator().manual_seed(4))[0]
    assert torch.equal(a1, a2) and not torch.equal(a1, a3)


def test_twin_critics_have_separate_heads():
    torch.manual_seed(0)
    arch = architecture("full", 7)
    qf1, qf2 = build_critic(arch), build_critic(arch)
    ptrs1 = {p.data_ptr() for p in qf1.parameters()}
    assert not ptrs1 & {p.data_ptr() for p in qf2.parameters()}
    obs, graph = _graph_batch()
    act = torch.zeros(*obs.shape[:2], 2)
    assert not torch.allclose(qf1(obs, act, graph), qf2(obs, act, graph))
    # a gradient step on qf1's output layer leaves qf2 unchanged
    before = [p.clone() for p in qf2.parameters()]
    qf1(obs, act, graph).sum().backward()
    assert all(p.grad is None for p in qf2.parameters())
    assert all(torch.equal(a, b) for a, b in zip(before, qf2.parameters(), strict=True))


def _encoder_weights(model):
    actor = build_actor(architecture(model, 7))
    return sum(p.numel() for name, p in actor.encoder.named_parameters() if "weight" in name)


def test_baseline_sizes_follow_the_paper():
    base = _encoder_weights("mlp_base")
    assert 3.5 < _encoder_weights("mlp_wider") / base < 4.0  # "approximately a factor of four"
    assert 2.0 < _encoder_weights("mlp_deeper") / base < 3.0  # "approximately doubling"


@pytest.mark.parametrize("model", list(MODELS))
def test_every_registered_model_builds_and_runs(model):
    torch.manual_seed(0)
    arch = architecture(model, 9 if MODELS[model].prev_compensation else 7)
    obs, graph = _graph_batch(F=arch["obs_dim"])
    action, log_prob, _ = build_actor(arch).get_action(obs, graph)
    q = build_critic(arch)(obs, action, graph)
    assert action.shape == (*obs.shape[:2], 2) and q.shape == obs.shape[:2]
    assert torch.isfinite(log_prob).all() and torch.isfinite(q).all()
