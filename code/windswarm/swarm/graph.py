"""The communication graph (:mod:`windswarm.swarm.graph`)
======================================================

Each robot talks to its ``k`` nearest robots (Euclidean distance between measured
positions, no self loops, nearest first). The graph is rebuilt at every step.

.. autosummary::

   knn   neighbour indices and relative positions r_ij = r_j - r_i
"""

from __future__ import annotations

import torch


def knn(positions: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """k-nearest-neighbour graph of each team, in pure torch.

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
    k = min(k, n - 1)
    # every pair's r_j - r_i once (E, n, n, 2): its squares give the distances, and the
    # neighbours' rows are rel_pos itself (the same subtraction a gather-then-subtract does)
    diff = positions[:, None, :, :] - positions[:, :, None, :]
    d2_x, d2_y = (diff * diff).unbind(-1)
    d2 = d2_x + d2_y  # (E, n, n)
    d2.diagonal(dim1=1, dim2=2).fill_(float("inf"))  # no self loops
    neighbors = torch.topk(d2, k, dim=-1, largest=False, sorted=True).indices  # (E, n, k)
    rel_pos = diff.gather(2, neighbors.unsqueeze(-1).expand(-1, -1, -1, 2))
    return neighbors, rel_pos
