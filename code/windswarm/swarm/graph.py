"""The communication graph (:mod:`windswarm.swarm.graph`)
======================================================

Each robot talks to its ``k`` nearest robots (Euclidean distance between measured
positions, no self loops, nearest first). The graph is rebuilt at every step.

Robots are ordered by the pair (squared distance, index): equal distances, which occur
only for exactly symmetric positions such as a noise-free lattice, go to the lower index
first. That is a total order, so the neighbour list (and with it the order of the sum
``sum_j r_ij`` and every later number) is one answer on every platform and device, the
order ``torch.sort(..., stable=True)`` gives.

On the CPU a compiled kernel builds the graph from each robot's neighbours at the
previous step: one pass over the other robots swaps in each one before the set's last,
then the set is sorted, nearly sorted already (about ``2 n`` comparisons a robot when the
set changes little). For non-finite positions or distances, for dtypes other than float32
and float64, and on other devices, :func:`knn_sort` builds the graph. Both give the same
indices.

.. autosummary::

   knn          neighbour indices and relative positions r_ij = r_j - r_i
   RunningKnn   knn step after step, starting from the last neighbours
   knn_sort     knn with a stable torch.sort, the reference, on any device
"""

from __future__ import annotations

import numba
import numpy as np
import torch


def knn(positions: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """k-nearest-neighbour graph of each team.

    Parameters
    ----------
    positions : Tensor, shape (E, n, 2)
        Robot positions, m.
    k : int
        Neighbours per robot; clipped to ``n - 1`` (then every other robot).

    Returns
    -------
    neighbors : LongTensor, shape (E, n, min(k, n - 1))
        ``neighbors[e, i]`` lists the robots nearest to ``i``, nearest first (equal
        distances by index), never ``i``.
    rel_pos : Tensor, shape (E, n, min(k, n - 1), 2)
        ``r_j - r_i`` for each listed neighbour ``j``, m.
    """
    E, n, _ = positions.shape
    return _knn(positions, k, _start_order(E, n))


class RunningKnn:
    """:func:`knn` of one batch of teams, step after step, faster than from scratch.

    Keeps each robot's neighbours from the last call as the start of the next search;
    the graph is :func:`knn`'s whatever the history (the environment keeps one per episode).

    Parameters
    ----------
    num_envs, n : int
        Teams and robots per team of the positions it will be given.
    """

    def __init__(self, num_envs: int, n: int) -> None:
        # each row a permutation of range(n), the last k nearest first: the kernel only
        # swaps its entries, so it stays one
        self._order = _start_order(num_envs, n)

    def __call__(self, positions: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        """:func:`knn` of ``positions`` (E, n, 2)."""
        if tuple(positions.shape[:2]) != self._order.shape[:2]:
            raise ValueError(
                f"RunningKnn of {self._order.shape[0]} teams of {self._order.shape[1]} robots "
                f"given positions of shape {tuple(positions.shape)}"
            )
        return _knn(positions, k, self._order)


def _start_order(num_envs: int, n: int) -> np.ndarray:
    return np.ascontiguousarray(np.broadcast_to(np.arange(n), (num_envs, n, n)))


def _knn(positions: torch.Tensor, k: int, order: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    E, n, _ = positions.shape
    k = min(k, n - 1)
    compiled = positions.device.type == "cpu" and positions.dtype in (torch.float32, torch.float64)
    p = positions.detach().numpy() if compiled else None
    if p is not None and k >= 1 and np.isfinite(p).all():
        neighbors = np.empty((E, n, k), dtype=np.int64)
        rel_pos = np.empty((E, n, k, 2), dtype=p.dtype)
        if _knn_kernel(p, k, order, neighbors, rel_pos):
            return torch.from_numpy(neighbors), torch.from_numpy(rel_pos)
    return knn_sort(positions, k)


def knn_sort(positions: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`knn` with a stable ``torch.sort``, on any device (the reference of the kernel).

    A stable sort of each robot's squared distances keeps equal ones in index order: the
    order (squared distance, index) of :func:`knn`, the same on every device.
    """
    k = min(k, positions.shape[1] - 1)
    # every pair's r_j - r_i once (E, n, n, 2): its squares give the distances, and the
    # neighbours' rows are rel_pos itself (the same subtraction a gather-then-subtract does)
    diff = positions[:, None, :, :] - positions[:, :, None, :]
    d2_x, d2_y = (diff * diff).unbind(-1)
    d2 = d2_x + d2_y  # (E, n, n)
    d2.diagonal(dim1=1, dim2=2).fill_(float("inf"))  # no self loops
    neighbors = torch.sort(d2, dim=-1, stable=True).indices[..., :k].contiguous()  # (E, n, k)
    rel_pos = diff.gather(2, neighbors.unsqueeze(-1).expand(-1, -1, -1, 2))
    return neighbors, rel_pos


# ---------------------------------------------------------------- compiled kernel


@numba.njit(cache=True)
def _before(d, a, b):  # pragma: no cover (compiled)
    # robot a comes before robot b: (d[a], a) < (d[b], b)
    return d[a] < d[b] or (d[a] == d[b] and a < b)


@numba.njit(cache=True)
def _knn_kernel(p, k, order, neighbors, rel_pos):  # pragma: no cover
    # knn_sort robot by robot for finite p, in p's dtype (d2 = dx * dx + dy * dy); False
    # where a distance overflows (then self, at inf, could tie with it). order[e, i, :k]
    # holds robot i's k nearest at the last call, nearest first; the rest of the row is
    # the other robots in any order.
    E, n = p.shape[0], p.shape[1]
    d = np.empty(n, dtype=p.dtype)
    for e in range(E):
        for i in range(n):
            xi, yi = p[e, i, 0], p[e, i, 1]
            for j in range(n):
                dx, dy = p[e, j, 0] - xi, p[e, j, 1] - yi
                d[j] = dx * dx + dy * dy
                if not np.isfinite(d[j]):
                    return False
            d[i] = np.inf  # no self loops: after every other robot
            o = order[e, i]
            # one pass over the others: a robot before the set's last takes its place
            # (robots passed over stay after the last, which only moves forward)
            last_at = _last(d, o, k)
            for m in range(k, n):
                if _before(d, o[m], o[last_at]):
                    o[m], o[last_at] = o[last_at], o[m]
                    last_at = _last(d, o, k)
            _insertion_sort(d, o, k)  # nearly sorted: the last order of the head
            for m in range(k):
                j = o[m]
                neighbors[e, i, m] = j
                rel_pos[e, i, m, 0] = p[e, j, 0] - xi
                rel_pos[e, i, m, 1] = p[e, j, 1] - yi
    return True


@numba.njit(cache=True)
def _last(d, o, k):  # pragma: no cover
    # the m < k whose robot o[m] comes last
    last_at = 0
    for m in range(1, k):
        if _before(d, o[last_at], o[m]):
            last_at = m
    return last_at


@numba.njit(cache=True)
def _insertion_sort(d, o, k):  # pragma: no cover
    # sort o[:k] by (d[o], o)
    for a in range(1, k):
        j, b = o[a], a
        while b > 0 and _before(d, j, o[b - 1]):
            o[b] = o[b - 1]
            b -= 1
        o[b] = j
