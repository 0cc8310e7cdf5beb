"""The kNN graph equals a brute-force reference."""

from __future__ import annotations

import pytest
import torch

from windswarm.swarm.formation import lattice
from windswarm.swarm.graph import knn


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
