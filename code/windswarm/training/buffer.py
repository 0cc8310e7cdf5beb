"""Replay of whole team graphs (:mod:`windswarm.training.buffer`)
================================================================

One sample is one team at one step: node features, the kNN graph, the action, the
per-robot reward and the same for the next observation. The graph is stored as the
neighbour indices (uint8 / int16) and ``sum_j r_ij`` (m): the graph layer is linear in
``r_ij`` so that sum is all it needs (:mod:`windswarm.agents.gcnn`), and it is 1/k of
the size of the relative positions. At n = 25, k = 12, F = 7 a sample is 2.7 kB,
2e5 samples 0.54 GB (allocated lazily).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor

from windswarm.agents.gcnn import Graph, make_graph
from windswarm.swarm.rng import check_generator


class Batch(NamedTuple):
    """A minibatch of B team graphs."""

    obs: Tensor  # (B, n, F)
    graph: Graph
    actions: Tensor  # (B, n, 2), unit box
    rewards: Tensor  # (B, n)
    next_obs: Tensor  # (B, n, F)
    next_graph: Graph


class ReplayBuffer:
    """Ring buffer of team-graph transitions.

    Parameters
    ----------
    capacity : int
        Team graphs held; the oldest are overwritten.
    n, k, obs_dim, action_dim : int
        Robots, neighbours, node feature width, action width.
    device : torch.device or str
    """

    FIELDS = (
        "obs",
        "neighbors",
        "rel_sum",
        "actions",
        "rewards",
        "next_obs",
        "next_neighbors",
        "next_rel_sum",
    )

    def __init__(
        self,
        capacity: int,
        n: int,
        k: int,
        obs_dim: int,
        action_dim: int = 2,
        device: str | torch.device = "cpu",
    ) -> None:
        self.capacity, self.n, self.k = int(capacity), n, k
        index_dtype = torch.uint8 if n <= 256 else torch.int16
        shapes = {
            "obs": ((n, obs_dim), torch.float32),
            "neighbors": ((n, k), index_dtype),
            "rel_sum": ((n, 2), torch.float32),
            "actions": ((n, action_dim), torch.float32),
            "rewards": ((n,), torch.float32),
        }
        shapes.update({f"next_{key}": shapes[key] for key in ("obs", "neighbors", "rel_sum")})
        self.data = {
            key: torch.empty(self.capacity, *shape, dtype=dtype, device=device)
            for key, (shape, dtype) in shapes.items()
        }
        self.device = torch.device(device)
        self.pos, self.size = 0, 0

    def __len__(self) -> int:
        return self.size

    def add(self, **batch: Tensor) -> None:
        """Append E transitions; each keyword of :attr:`FIELDS` has a leading axis E."""
        E = batch["obs"].shape[0]
        idx = (self.pos + torch.arange(E, device=self.device)) % self.capacity
        for key in self.FIELDS:
            self.data[key][idx] = batch[key].to(self.data[key].dtype)
        self.pos = (self.pos + E) % self.capacity
        self.size = min(self.size + E, self.capacity)

    def sample(self, batch_size: int, generator: torch.Generator | None) -> Batch:
        """B transitions drawn uniformly with replacement, graphs rebuilt.

        The indices are drawn on the buffer's device, so ``generator`` must be there too
        (:func:`windswarm.swarm.rng.make_generator`); :class:`GeneratorDeviceError` otherwise.
        """
        check_generator(generator, self.device, "ReplayBuffer.sample indices")
        idx = torch.randint(0, self.size, (batch_size,), generator=generator, device=self.device)
        d = {key: value.index_select(0, idx) for key, value in self.data.items()}
        return Batch(
            obs=d["obs"],
            graph=make_graph(d["neighbors"], self.n, rel_sum=d["rel_sum"]),
            actions=d["actions"],
            rewards=d["rewards"],
            next_obs=d["next_obs"],
            next_graph=make_graph(d["next_neighbors"], self.n, rel_sum=d["next_rel_sum"]),
        )

    def all_obs(self) -> Tensor:
        """The stored observations, (size, n, F) (to fit the input normaliser)."""
        return self.data["obs"][: self.size]

    def state_dict(self) -> dict:
        """The filled part only, for resuming."""
        return {
            "pos": self.pos,
            "size": self.size,
            "data": {key: value[: self.size].clone() for key, value in self.data.items()},
        }

    def load_state_dict(self, state: dict) -> None:
        self.pos, self.size = int(state["pos"]), int(state["size"])
        for key, value in state["data"].items():
            self.data[key][: self.size] = value
