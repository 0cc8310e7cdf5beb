"""The paper's graph convolution (:mod:`windswarm.agents.gcnn`)
==============================================================

Eq. (graph_conv) of Patino et al. (2023), Sec. III, for robot ``i`` with neighbours
``N_i`` (its k nearest robots, no self loop) and ``r_ij = r_j - r_i``:

    h_i' = sigma( Theta1 h_i + Theta2 sum_{j in N_i} (h_j || r_ij) )

The sum is linear, so it splits exactly into ``Theta2_h (A H)_i + Theta2_r sum_j r_ij``:
``A H`` is one batched adjacency product and ``sum_j r_ij`` is computed once per graph
(it does not change between layers), instead of gathering ``k`` neighbour vectors per
node and layer. ``Theta1`` and ``Theta2`` are then applied as one matrix to
``[h_i, (A H)_i, sum_j r_ij]``.

.. autosummary::

   Graph         the per-graph quantities every layer needs (A, sum_j r_ij, degree)
   make_graph    build a :class:`Graph` from neighbour indices and relative positions
   GraphConv     one layer of eq. (graph_conv), optionally without r_ij
   GCNNEncoder   the paper's stack: two layers of 64 with ReLU
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor, nn

AGGREGATIONS = ("sum", "mean")


class Graph(NamedTuple):
    """A batch of team graphs, in the form the layers consume.

    Attributes
    ----------
    adjacency : Tensor, shape (B, n, n)
        ``A[b, i, j]`` = number of times robot ``j`` is a neighbour of ``i`` (0 or 1).
    rel_sum : Tensor, shape (B, n, 2)
        ``sum_{j in N_i} r_ij``, m.
    degree : Tensor, shape (B, n, 1)
        ``|N_i|`` (= k), for mean aggregation.
    rel_mean : Tensor, shape (B, n, 2), optional
        ``rel_sum / degree``, m: computed once per graph, not once per layer and pass.
    """

    adjacency: Tensor
    rel_sum: Tensor
    degree: Tensor
    rel_mean: Tensor | None = None


def make_graph(
    neighbors: Tensor,
    n: int,
    rel_pos: Tensor | None = None,
    rel_sum: Tensor | None = None,
    dtype: torch.dtype = torch.float32,
) -> Graph:
    """Build the dense adjacency and ``sum_j r_ij`` of a batch of kNN graphs.

    Parameters
    ----------
    neighbors : LongTensor (or any integer dtype), shape (B, n, k)
        Indices of the neighbours of each robot.
    n : int
        Robots per graph.
    rel_pos : Tensor, shape (B, n, k, 2), optional
        ``r_j - r_i`` in m for each neighbour; give this or ``rel_sum``.
    rel_sum : Tensor, shape (B, n, 2), optional
        ``sum_j r_ij`` in m, when already reduced (the replay buffer stores it).
    dtype : torch.dtype
        Floating type of the adjacency.

    Returns
    -------
    Graph
    """
    if (rel_pos is None) == (rel_sum is None):
        raise ValueError("make_graph: give exactly one of rel_pos and rel_sum")
    B, _, k = neighbors.shape
    adjacency = torch.zeros(B, n, n, dtype=dtype, device=neighbors.device)
    ones = torch.ones(1, 1, 1, dtype=dtype, device=neighbors.device).expand(B, n, k)
    adjacency.scatter_add_(2, neighbors.long(), ones)  # A[b, i, N_i] += 1
    if rel_sum is None:
        rel_sum = rel_pos.sum(dim=2)  # (B, n, 2)
    rel_sum = rel_sum.to(dtype)
    degree = torch.full((B, n, 1), float(k), dtype=dtype, device=neighbors.device)
    return Graph(adjacency, rel_sum, degree, rel_sum / degree)


class GraphConv(nn.Module):
    """One layer ``Theta1 h_i + Theta2 sum_j (h_j || r_ij)`` (no activation).

    Parameters
    ----------
    in_dim, out_dim : int
        Feature widths ``c_l`` and ``c_{l+1}``.
    use_relpos : bool
        Concatenate ``r_ij`` to the neighbour features (the paper's full model);
        ``False`` is the ablation "no relative position".
    aggregation : {"sum", "mean"}
        ``sum`` is the paper's equation; ``mean`` divides the neighbour term by ``|N_i|``
        (what the authors' code ran).

    Notes
    -----
    ``self.linear`` holds ``[Theta1 | Theta2]`` with a bias: its weight has shape
    ``(out_dim, in_dim + in_dim [+ 2])``; :attr:`theta1` and :attr:`theta2` are views.
    """

    def __init__(
        self, in_dim: int, out_dim: int, use_relpos: bool = True, aggregation: str = "sum"
    ) -> None:
        super().__init__()
        if aggregation not in AGGREGATIONS:
            raise ValueError(f"aggregation must be one of {AGGREGATIONS}, got {aggregation!r}")
        self.in_dim, self.out_dim = in_dim, out_dim
        self.use_relpos, self.aggregation = use_relpos, aggregation
        self.linear = nn.Linear(2 * in_dim + (2 if use_relpos else 0), out_dim)

    @property
    def theta1(self) -> Tensor:
        """Root weight ``Theta1``, shape (out_dim, in_dim)."""
        return self.linear.weight[:, : self.in_dim]

    @property
    def theta2(self) -> Tensor:
        """Neighbour weight ``Theta2``, shape (out_dim, in_dim [+ 2])."""
        return self.linear.weight[:, self.in_dim :]

    def forward(self, h: Tensor, graph: Graph) -> Tensor:
        """h: (B, n, in_dim) -> (B, n, out_dim)."""
        h_agg = torch.bmm(graph.adjacency, h)  # (B, n, in_dim)  sum_{j in N_i} h_j
        rel = graph.rel_sum  # (B, n, 2)  sum_{j in N_i} r_ij
        if self.aggregation == "mean":
            h_agg = h_agg / graph.degree
            rel = graph.rel_mean if graph.rel_mean is not None else rel / graph.degree
        parts = (h, h_agg, rel) if self.use_relpos else (h, h_agg)
        return self.linear(torch.cat(parts, dim=-1))  # Theta1 h_i + Theta2 sum_j (h_j || r_ij)


class GCNNEncoder(nn.Module):
    """The paper's GCNN: graph layers with ReLU after each (default two of 64).

    Parameters
    ----------
    in_dim : int
        Width of the node input (state, or state || action for a critic).
    hidden : tuple of int
        Width of each graph layer.
    use_relpos, aggregation
        See :class:`GraphConv`.
    """

    uses_graph = True

    def __init__(
        self,
        in_dim: int,
        hidden: tuple[int, ...] = (64, 64),
        use_relpos: bool = True,
        aggregation: str = "sum",
    ) -> None:
        super().__init__()
        widths = (in_dim, *hidden)
        self.layers = nn.ModuleList(
            GraphConv(a, b, use_relpos, aggregation)
            for a, b in zip(widths, widths[1:], strict=False)
        )
        self.out_dim = widths[-1]

    def forward(self, x: Tensor, graph: Graph) -> Tensor:
        """x: (B, n, in_dim) -> (B, n, hidden[-1])."""
        h = x
        for layer in self.layers:
            # out of place: an in-place ReLU on the (view) output of a 3-D linear makes
            # autograd rebuild it through as_strided copies in the backward pass
            h = torch.relu(layer(h, graph))
        return h
