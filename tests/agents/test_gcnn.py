"""The graph layer and the encoders: the paper's equation, equivariance, ablation inputs."""

import pytest
import torch

from windswarm.agents.gcnn import GraphConv, make_graph
from windswarm.agents.registry import MODELS, architecture, build_actor, build_critic

torch.set_num_threads(1)


def random_graph(B=3, n=7, k=4, seed=0):
    g = torch.Generator().manual_seed(seed)
    neighbors = torch.stack([torch.randperm(n - 1, generator=g)[:k] for _ in range(B * n)]).view(
        B, n, k
    )
    own = torch.arange(n).view(1, n, 1)
    neighbors = neighbors + (neighbors >= own).long()  # skip self: no self loops
    positions = torch.randn(B, n, 2, generator=g) * 2
    rel_pos = (
        positions.gather(1, neighbors.view(B, n * k, 1).expand(-1, -1, 2)).view(B, n, k, 2)
        - positions[:, :, None, :]
    )
    return neighbors, rel_pos


@pytest.mark.parametrize("use_relpos", [True, False])
@pytest.mark.parametrize("aggregation", ["sum", "mean"])
def test_graph_conv_equals_naive_per_node_loop(use_relpos, aggregation):
    torch.manual_seed(0)
    B, n, k, c_in, c_out = 3, 7, 4, 5, 6
    neighbors, rel_pos = random_graph(B, n, k)
    layer = GraphConv(c_in, c_out, use_relpos, aggregation).double()
    h = torch.randn(B, n, c_in, dtype=torch.float64)
    fast = layer(h, make_graph(neighbors, n, rel_pos=rel_pos.double(), dtype=torch.float64))

    theta1, theta2, bias = layer.theta1, layer.theta2, layer.linear.bias
    naive = torch.empty(B, n, c_out, dtype=torch.float64)
    for b in range(B):
        for i in range(n):
            acc = torch.zeros(theta2.shape[1], dtype=torch.float64)
            for jj in range(k):
                j = neighbors[b, i, jj]
                h_j = h[b, j]
                msg = torch.cat([h_j, rel_pos[b, i, jj].double()]) if use_relpos else h_j
                acc = acc + msg  # sum_j (h_j || r_ij)
            if aggregation == "mean":
                acc = acc / k
            naive[b, i] = theta1 @ h[b, i] + theta2 @ acc + bias
    torch.testing.assert_close(fast, naive, rtol=1e-12, atol=1e-12)


def _permute(perm, x, neighbors, rel_pos):
    inv = torch.argsort(perm)
    return x[:, perm], inv[neighbors[:, perm]], rel_pos[:, perm]


@pytest.mark.parametrize("model", ["full", "no_relpos", "mlp_base"])
def test_networks_are_permutation_equivariant(model):
    torch.manual_seed(0)
    B, n, k, F = 2, 9, 4, 7
    neighbors, rel_pos = random_graph(B, n, k, seed=1)
    arch = architecture(model, F)
    actor, critic = build_actor(arch).double(), build_critic(arch).double()
    obs = torch.randn(B, n, F, dtype=torch.float64)
    act = torch.rand(B, n, 2, dtype=torch.float64) * 2 - 1
    perm = torch.randperm(n)
    p_obs, p_nbr, p_rel = _permute(perm, obs, neighbors, rel_pos)
    g = make_graph(neighbors, n, rel_pos=rel_pos, dtype=torch.float64)
    pg = make_graph(p_nbr, n, rel_pos=p_rel, dtype=torch.float64)
    mean, log_std = actor(obs, g)
    p_mean, p_log_std = actor(p_obs, pg)
    torch.testing.assert_close(p_mean, mean[:, perm])
    torch.testing.assert_close(p_log_std, log_std[:, perm])
    torch.testing.assert_close(critic(p_obs, act[:, perm], pg), critic(obs, act, g)[:, perm])


def _outputs(model, neighbors, rel_pos, seed=0):
    torch.manual_seed(seed)
    B, n, _ = neighbors.shape
    arch = architecture(model, 7)
    actor, critic = build_actor(arch), build_critic(arch)
    obs = torch.randn(B, n, arch["obs_dim"], generator=torch.Generator().manual_seed(5))
    act = torch.rand(B, n, 2, generator=torch.Generator().manual_seed(6))
    g = make_graph(neighbors, n, rel_pos=rel_pos)
    return torch.cat([actor(obs, g)[0].flatten(), critic(obs, act, g).flatten()])


def test_no_relpos_does_not_depend_on_positions_but_full_does():
    neighbors, rel_pos = random_graph(seed=2)
    moved = rel_pos * 3.0 + 1.0
    same = _outputs("no_relpos", neighbors, rel_pos), _outputs("no_relpos", neighbors, moved)
    torch.testing.assert_close(*same)
    full = _outputs("full", neighbors, rel_pos), _outputs("full", neighbors, moved)
    assert not torch.allclose(*full)


@pytest.mark.parametrize("model", [m for m, s in MODELS.items() if s.encoder == "mlp"])
def test_mlps_do_not_depend_on_neighbours(model):
    neighbors, rel_pos = random_graph(seed=3)
    other_neighbors, other_rel = random_graph(seed=4)
    a, b = _outputs(model, neighbors, rel_pos), _outputs(model, other_neighbors, other_rel)
    torch.testing.assert_close(a, b)
    gc = (
        _outputs("no_relpos", neighbors, rel_pos),
        _outputs("no_relpos", other_neighbors, other_rel),
    )
    assert not torch.allclose(*gc)


def test_graph_layers_stack_the_gcnn_and_leave_the_mlp_alone():
    three = architecture("full", 7, "mean", graph_layers=3)
    assert three["hidden"] == [64, 64, 64]
    assert len(build_actor(three).encoder.layers) == 3
    assert architecture("mlp_base", 7, "mean", graph_layers=3) == architecture("mlp_base", 7)
    with pytest.raises(ValueError, match="graph_layers = 0"):
        architecture("full", 7, graph_layers=0)
