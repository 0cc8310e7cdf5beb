"""Per-robot MLPs (:mod:`windswarm.agents.mlp`)
==============================================

The ablation's baselines replace the GCNN by an MLP shared across the robots: each
robot sees only its own state (Sec. IV, Experiment 3). The decoders of every model
are MLPs too.

.. autosummary::

   mlp          Linear/ReLU stack with a linear output layer
   MLPEncoder   shared per-robot encoder: Base (64, 64), Wider (128, 128), Deeper (64 x 4)
"""

from __future__ import annotations

from torch import Tensor, nn

from windswarm.agents.gcnn import Graph


def mlp(in_dim: int, hidden: tuple[int, ...], out_dim: int | None = None) -> nn.Sequential:
    """``in_dim -> hidden[0] -> ... -> hidden[-1] [-> out_dim]``, ReLU after each hidden layer.

    With ``out_dim`` the last layer is linear (no activation), as the paper's decoders.
    """
    layers: list[nn.Module] = []
    for a, b in zip((in_dim, *hidden), hidden, strict=False):
        layers += [nn.Linear(a, b), nn.ReLU(inplace=True)]
    if out_dim is not None:
        layers.append(nn.Linear(hidden[-1] if hidden else in_dim, out_dim))
    return nn.Sequential(*layers)


class MLPEncoder(nn.Module):
    """A per-robot MLP standing where the GCNN stands; it ignores the graph.

    Parameters
    ----------
    in_dim : int
        Width of the node input.
    hidden : tuple of int
        Hidden widths, ReLU after each: Base ``(64, 64)``, Wider ``(128, 128)``,
        Deeper ``(64, 64, 64, 64)``.
    """

    uses_graph = False

    def __init__(self, in_dim: int, hidden: tuple[int, ...] = (64, 64)) -> None:
        super().__init__()
        self.net = mlp(in_dim, hidden)
        self.out_dim = hidden[-1]

    def forward(self, x: Tensor, graph: Graph | None = None) -> Tensor:
        """x: (B, n, in_dim) -> (B, n, hidden[-1]); ``graph`` is not used."""
        # on rows (B n, in_dim): a 2-D linear is one addmm, without views for autograd
        return self.net(x.reshape(-1, x.shape[-1])).view(*x.shape[:-1], self.out_dim)
