"""The communication graph (:mod:`windswarm.swarm.graph`)
======================================================

Each robot talks to its ``k`` nearest robots (Euclidean distance between measured
positions, no self loops, nearest first). The graph is rebuilt at every step.

Equal distances are ordered as ``torch.topk`` orders them on the CPU, by selecting the
``k``-th nearest with ``std::nth_element`` and sorting the ones before it with
``std::sort`` (libstdc++'s introselect and insertion sort). That order sets the order of
the neighbour list, so of the sum ``sum_j r_ij`` and every later number.

On the CPU a compiled kernel builds the graph. Without equal distances among the ``k + 1``
nearest the answer is unique, and the kernel finds it from each robot's neighbours at the
previous step: one pass over the other robots swaps in each one nearer than the set's
farthest, then the set is sorted, nearly sorted already (about ``2 n`` comparisons a robot
when the set changes little). With equal distances it repeats topk's two algorithms step
for step. Where it would leave the paths it repeats (non-finite positions; ``k > 17`` or
``64 k <= n`` with ties; introselect's depth limit), for dtypes other than float32 and
float64, and on other devices, ``torch.topk`` itself builds the graph. Every path gives
the same indices.

.. autosummary::

   knn          neighbour indices and relative positions r_ij = r_j - r_i
   RunningKnn   knn step after step, starting from the last neighbours
   knn_topk     knn with torch.topk, the reference, on any device
"""

from __future__ import annotations

import numba
import numpy as np
import torch

_INSERTION_SORT_MAX = 16  # libstdc++'s _S_threshold: std::sort of at most 16 is one insertion sort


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
        ``neighbors[e, i]`` lists the robots nearest to ``i``, nearest first, never ``i``.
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
        exact_ok = k - 1 <= _INSERTION_SORT_MAX and 64 * k > n  # topk's paths the kernel repeats
        depth_limit = 2 * (n.bit_length() - 1)  # nth_element's: 2 * std::__lg(n)
        if _knn_kernel(p, k, exact_ok, depth_limit, order, neighbors, rel_pos):
            return torch.from_numpy(neighbors), torch.from_numpy(rel_pos)
    return knn_topk(positions, k)


def knn_topk(positions: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`knn` with ``torch.topk``, on any device (the reference the kernel matches)."""
    k = min(k, positions.shape[1] - 1)
    # every pair's r_j - r_i once (E, n, n, 2): its squares give the distances, and the
    # neighbours' rows are rel_pos itself (the same subtraction a gather-then-subtract does)
    diff = positions[:, None, :, :] - positions[:, :, None, :]
    d2_x, d2_y = (diff * diff).unbind(-1)
    d2 = d2_x + d2_y  # (E, n, n)
    d2.diagonal(dim1=1, dim2=2).fill_(float("inf"))  # no self loops
    neighbors = torch.topk(d2, k, dim=-1, largest=False, sorted=True).indices  # (E, n, k)
    rel_pos = diff.gather(2, neighbors.unsqueeze(-1).expand(-1, -1, -1, 2))
    return neighbors, rel_pos


# ---------------------------------------------------------------- compiled kernel
# Each function repeats the libstdc++ routine of its name on (value, index) pairs held in
# two arrays, comparing values with `<` only, as topk's comparator does without NaN.


@numba.njit(cache=True)
def _swap(v, ix, a, b):  # pragma: no cover (compiled)
    v[a], v[b] = v[b], v[a]
    ix[a], ix[b] = ix[b], ix[a]


@numba.njit(cache=True)
def _insertion_sort(v, ix, first, last):  # pragma: no cover
    for i in range(first + 1, last):
        val, val_ix = v[i], ix[i]
        if val < v[first]:  # move [first, i) up by one
            for j in range(i, first, -1):
                v[j], ix[j] = v[j - 1], ix[j - 1]
            v[first], ix[first] = val, val_ix
        else:  # __unguarded_linear_insert
            j = i
            while val < v[j - 1]:
                v[j], ix[j] = v[j - 1], ix[j - 1]
                j -= 1
            v[j], ix[j] = val, val_ix


@numba.njit(cache=True)
def _move_median_to_first(v, ix, result, a, b, c):  # pragma: no cover
    if v[a] < v[b]:
        if v[b] < v[c]:
            _swap(v, ix, result, b)
        elif v[a] < v[c]:
            _swap(v, ix, result, c)
        else:
            _swap(v, ix, result, a)
    elif v[a] < v[c]:
        _swap(v, ix, result, a)
    elif v[b] < v[c]:
        _swap(v, ix, result, c)
    else:
        _swap(v, ix, result, b)


@numba.njit(cache=True)
def _unguarded_partition_pivot(v, ix, first, last):  # pragma: no cover
    _move_median_to_first(v, ix, first, first + 1, first + (last - first) // 2, last - 1)
    pivot, lo, hi = first, first + 1, last
    while True:  # __unguarded_partition(first + 1, last, first)
        while v[lo] < v[pivot]:
            lo += 1
        hi -= 1
        while v[pivot] < v[hi]:
            hi -= 1
        if not lo < hi:
            return lo
        _swap(v, ix, lo, hi)
        lo += 1


@numba.njit(cache=True)
def _nth_element(v, ix, nth, depth_limit):  # pragma: no cover
    # std::__introselect over the whole array; False where it would fall back to
    # __heap_select (depth limit reached), which this kernel does not repeat
    first, last = 0, v.shape[0]
    while last - first > 3:
        if depth_limit == 0:
            return False
        depth_limit -= 1
        cut = _unguarded_partition_pivot(v, ix, first, last)
        if cut <= nth:
            first = cut
        else:
            last = cut
    _insertion_sort(v, ix, first, last)
    return True


@numba.njit(cache=True)
def _topk_row(d, k, depth_limit, v, ix):  # pragma: no cover
    # topk(d, k) of one row as torch does it: nth_element(k - 1), then std::sort of the
    # first k - 1 (one insertion sort, k <= 17); the indices are left in ix[:k]
    for j in range(d.shape[0]):
        v[j], ix[j] = d[j], j
    if not _nth_element(v, ix, k - 1, depth_limit):
        return False
    _insertion_sort(v, ix, 0, k - 1)
    return True


@numba.njit(cache=True)
def _knn_kernel(p, k, exact_ok, depth_limit, order, neighbors, rel_pos):  # pragma: no cover
    # knn_topk robot by robot for finite p, in p's dtype (d2 = dx * dx + dy * dy); False
    # where it cannot give topk's answer. order[e, i, :k] holds robot i's k nearest at the
    # last call, nearest first; the rest of the row is the other robots in any order.
    E, n = p.shape[0], p.shape[1]
    d = np.empty(n, dtype=p.dtype)
    v = np.empty(n, dtype=p.dtype)
    ix = np.empty(n, dtype=np.int64)
    for e in range(E):
        for i in range(n):
            xi, yi = p[e, i, 0], p[e, i, 1]
            for j in range(n):
                dx, dy = p[e, j, 0] - xi, p[e, j, 1] - yi
                d[j] = dx * dx + dy * dy
            d[i] = np.inf
            o = order[e, i]
            # one pass over the others: a robot nearer than the set's farthest takes its
            # place (robots passed over stay at least as far as the shrinking farthest)
            far, far_at = _farthest(d, o, k)
            for m in range(k, n):
                if d[o[m]] < far:
                    o[m], o[far_at] = o[far_at], o[m]
                    far, far_at = _farthest(d, o, k)
            tie = False
            for m in range(k, n):  # equal distances across the k-th place
                tie |= d[o[m]] == far
            if not tie:
                _insertion_sort_by(d, o, k)  # nearly sorted: the last order of the head
                for m in range(k - 1):
                    tie |= d[o[m]] == d[o[m + 1]]
            if tie:  # equal distances among the k + 1 nearest: topk's own order
                if not (exact_ok and _topk_row(d, k, depth_limit, v, ix)):
                    return False
                for m in range(k):
                    neighbors[e, i, m] = ix[m]
            else:
                for m in range(k):
                    neighbors[e, i, m] = o[m]
            for m in range(k):
                j = neighbors[e, i, m]
                rel_pos[e, i, m, 0] = p[e, j, 0] - xi
                rel_pos[e, i, m, 1] = p[e, j, 1] - yi
    return True


@numba.njit(cache=True)
def _farthest(d, o, k):  # pragma: no cover
    # the largest d[o[m]] for m < k and the first m where it is
    far, far_at = d[o[0]], 0
    for m in range(1, k):
        if d[o[m]] > far:
            far, far_at = d[o[m]], m
    return far, far_at


@numba.njit(cache=True)
def _insertion_sort_by(d, o, k):  # pragma: no cover
    # sort o[:k] by d[o]; equal keys are caught by the caller, so stability is moot
    for a in range(1, k):
        j, b = o[a], a
        while b > 0 and d[j] < d[o[b - 1]]:
            o[b] = o[b - 1]
            b -= 1
        o[b] = j
