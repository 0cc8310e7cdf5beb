"""The kNN graph orders robots by (distance^2, index): a stable sort, a brute force, the kernel."""

from __future__ import annotations

import pytest
import torch

from windswarm.swarm.formation import lattice
from windswarm.swarm.graph import RunningKnn, knn, knn_sort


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


def stable_sort_reference(positions: torch.Tensor, k: int) -> torch.Tensor:
    """Neighbour indices by ``torch.sort(stable=True)`` of the squared distances, k first."""
    diff = positions[:, None, :, :] - positions[:, :, None, :]
    d2 = diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1]
    d2 = d2 + torch.diag(torch.full((positions.shape[1],), float("inf"), dtype=d2.dtype))
    return torch.sort(d2, dim=-1, stable=True).indices[..., : min(k, positions.shape[1] - 1)]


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


def test_equal_distances_go_to_the_lower_index():
    # the centre of a 3 x 3 lattice has four robots at one spacing and four at sqrt(2)
    neighbors, _ = knn(lattice(3, 0.8)[None], 8)
    assert neighbors[0, 4].tolist() == [1, 3, 5, 7, 0, 2, 6, 8]
    # a corner: two at one spacing, then the diagonal, then two at two spacings
    assert neighbors[0, 0].tolist() == [1, 3, 4, 2, 6, 5, 7, 8]


def test_exact_lattice_equals_the_brute_force_order():
    # float64 lattice distances are exact, so Python's sort of (d, j) is the reference too
    positions = lattice(5, 0.8).double()[None]
    neighbors, rel_pos = knn(positions, 12)
    ref = brute_force(positions, 12)
    assert neighbors[0].tolist() == [[j for _, j in row] for row in ref[0]]
    got = (rel_pos**2).sum(-1)[0]
    want = torch.tensor([[d for d, _ in row] for row in ref[0]], dtype=torch.float64)
    torch.testing.assert_close(got, want)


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
@pytest.mark.parametrize("k", [1, 2, 8, 12, 16, 17, 20, 99])
def test_kernel_equals_a_stable_sort_on_tie_heavy_lattices(side, k):
    # the neighbour order sets sum_j r_ij's rounding: it must be the stable sort's
    for pos in _tie_heavy_positions(side, 6, seed=side * 100 + k):
        for dtype in (torch.float32, torch.float64):
            p = pos.to(dtype)
            got, want = knn(p, k), knn_sort(p, k)
            assert torch.equal(got[0], stable_sort_reference(p, k))
            assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])
            assert got[1].dtype == want[1].dtype == dtype


@pytest.mark.parametrize(("E", "n", "k"), [(8, 25, 12), (4, 100, 12), (16, 9, 8), (3, 50, 49)])
def test_kernel_equals_a_stable_sort_on_random_positions(E, n, k):
    g = torch.Generator().manual_seed(E * n + k)
    for dtype in (torch.float32, torch.float64):
        p = 10 * torch.rand(E, n, 2, generator=g, dtype=dtype)
        got = knn(p, k)
        assert torch.equal(got[0], stable_sort_reference(p, k))
        assert torch.equal(got[1], knn_sort(p, k)[1])


def test_running_graph_is_knn_whatever_the_history():
    # RunningKnn starts each search from the last neighbours: speed only, the same graph
    g = torch.Generator().manual_seed(5)
    running = RunningKnn(4, 25)
    steps = [lattice(5, 0.8).float() + 0.1 * torch.randn(4, 25, 2, generator=g)]
    for _ in range(30):
        steps.append(steps[-1] + 0.05 * torch.randn(4, 25, 2, generator=g))
    exact = lattice(5, 0.8).float().expand(4, 25, 2)  # ties after a history without
    for pos in steps + [exact] + steps[::-1] + [exact] + steps[::3]:
        got, want = running(pos, 12), knn_sort(pos, 12)
        assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])
    with pytest.raises(ValueError, match="4 teams of 25 robots"):
        running(steps[0][:2], 12)


def test_non_finite_positions_take_the_stable_sort():
    pos = lattice(3, 0.8)[None].clone()
    pos[0, 4, 0] = float("nan")
    got, want = knn(pos, 4), knn_sort(pos, 4)
    assert torch.equal(got[0], want[0])
    torch.testing.assert_close(got[1], want[1], equal_nan=True, rtol=0, atol=0)


def test_overflowing_distances_take_the_stable_sort():
    # finite positions whose squared distance is inf in float32: the reference decides
    pos = torch.tensor([[[0.0, 0.0], [3e19, 0.0], [-3e19, 0.0], [1.0, 0.0]]])
    got, want = knn(pos, 3), knn_sort(pos, 3)
    assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])


def test_half_precision_positions_take_the_stable_sort():
    pos = lattice(4, 0.8) + 0.01 * torch.randn(1, 16, 2, generator=torch.Generator().manual_seed(2))
    got, want = knn(pos.half(), 5), knn_sort(pos.half(), 5)
    assert torch.equal(got[0], want[0]) and got[1].dtype == torch.float16
