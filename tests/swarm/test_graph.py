"""The kNN graph equals a brute-force reference, and its compiled kernel equals torch.topk."""

from __future__ import annotations

import pytest
import torch

from windswarm.swarm.formation import lattice
from windswarm.swarm.graph import RunningKnn, knn, knn_topk


def brute_force(positions: torch.Tensor, k: int) -> list[list[list[tuple[float, int]]]]:
    """(distance^2, j) of the k nearest other robots of each robot, nearest first."""
    out = []
    for team in positions.tolist():
        rows = []
        for i, (xi, yi) in enumerate(team):
            d = sorted(((xj - xi) ** 2 + (yj - yi) ** 2, j) for j, (xj, yj) in enumerate(team))
            rows.append([pair for pair in d if pair[1] != i][:k])
        out.append(rows)
    return out


@pytest.mark.parametrize(("n", "k"), [(9, 1), (25, 4), (25, 12), (25, 24), (16, 40), (2, 1)])
def test_knn_equals_brute_force(n, k):
    positions = torch.rand(
        3, n, 2, generator=torch.Generator().manual_seed(n + k), dtype=torch.float64
    )
    neighbors, rel_pos = knn(10 * positions, k)
    ref = brute_force(10 * positions, k)
    k_eff = min(k, n - 1)
    assert neighbors.shape == (3, n, k_eff) and rel_pos.shape == (3, n, k_eff, 2)
    assert neighbors.tolist() == [[[j for _, j in row] for row in team] for team in ref]
    expected = (10 * positions)[0, neighbors[0]] - (10 * positions)[0, :, None]
    torch.testing.assert_close(rel_pos[0], expected, rtol=0, atol=0)


def test_knn_on_a_lattice_with_ties():
    # equal distances: the indices may be any of the tied robots, the distances may not
    positions = lattice(5, 0.8)[None]
    neighbors, rel_pos = knn(positions, 12)
    ref = brute_force(positions, 12)
    got = (rel_pos**2).sum(-1)[0]
    want = torch.tensor([[d for d, _ in row] for row in ref[0]], dtype=torch.float64)
    torch.testing.assert_close(got, want)
    i = torch.arange(25)[:, None]
    assert not (neighbors[0] == i).any()  # no self loops
    assert (neighbors[0].sort(-1).values.diff(dim=-1) > 0).all()  # no repeats


def _tie_heavy_positions(side: int, teams: int, seed: int) -> list[torch.Tensor]:
    """Lattices exact, jittered and quantised to 5 cm: many equal distances."""
    g = torch.Generator().manual_seed(seed)
    base = lattice(side, 0.8).float()
    out = []
    for noise in (0.0, 1e-6, 1e-3, 0.1):
        pos = base + noise * torch.randn(teams, side * side, 2, generator=g)
        out += [pos, torch.round(pos * 20) / 20]
    return out


@pytest.mark.parametrize("side", [2, 3, 5, 7, 10])
@pytest.mark.parametrize("k", [1, 2, 8, 12, 16, 17, 20])
def test_kernel_breaks_ties_as_torch_topk(side, k):
    # the neighbour order sets sum_j r_ij's rounding: it must be topk's, ties included
    for pos in _tie_heavy_positions(side, 6, seed=side * 100 + k):
        for dtype in (torch.float32, torch.float64):
            p = pos.to(dtype)
            got, want = knn(p, k), knn_topk(p, k)
            assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])
            assert got[1].dtype == want[1].dtype == dtype


def test_running_graph_is_knn_whatever_the_history():
    # RunningKnn starts each search from the last neighbours: speed only, the same graph
    g = torch.Generator().manual_seed(5)
    running = RunningKnn(4, 25)
    steps = [lattice(5, 0.8).float() + 0.1 * torch.randn(4, 25, 2, generator=g)]
    for _ in range(30):
        steps.append(steps[-1] + 0.05 * torch.randn(4, 25, 2, generator=g))
    for pos in steps + steps[::-1] + steps[::3]:
        got, want = running(pos, 12), knn_topk(pos, 12)
        assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])
    with pytest.raises(ValueError, match="4 teams of 25 robots"):
        running(steps[0][:2], 12)


def test_non_finite_positions_take_torch_topk():
    pos = lattice(3, 0.8)[None].clone()
    pos[0, 4, 0] = float("nan")
    got, want = knn(pos, 4), knn_topk(pos, 4)
    assert torch.equal(got[0], want[0])
    torch.testing.assert_close(got[1], want[1], equal_nan=True, rtol=0, atol=0)


def test_half_precision_positions_take_torch_topk():
    pos = lattice(4, 0.8) + 0.01 * torch.randn(1, 16, 2, generator=torch.Generator().manual_seed(2))
    got, want = knn(pos.half(), 5), knn_topk(pos.half(), 5)
    assert torch.equal(got[0], want[0]) and got[1].dtype == torch.float16
