"""Formations and desired trajectories (:mod:`windswarm.swarm.formation`)
=====================================================================

A team of ``n = s^2`` robots starts on an ``s x s`` square lattice whose lower-left
corner is drawn uniformly so that the lattice fits in the ``lx x ly`` domain. Robot
``i = row * s + col`` sits at ``corner + spacing * (col, row)``; robot 0 is the
bottom-left one.

The whole formation then follows one of three desired trajectories ``r_d(t)``,
translating without rotation, with ``v_d = r_d'`` and the feed-forward ``a_d = r_d''``:

- ``station``: hold the start lattice (what the authors ran), ``v_d = a_d = 0``;
- ``line``: constant velocity ``target_speed`` along a drawn heading, ``a_d = 0``;
- ``circle``: along a circle of radius ``target_radius`` through the start, at
  ``target_speed``, starting at a drawn phase, ``a_d = -omega^2 (r_d - centre)``.

Robot positions are not wrapped: the domain is periodic only for sampling the wind.

.. autosummary::

   lattice   the s x s lattice offsets
   Targets   r_d, v_d and a_d of each environment at every control step
"""

from __future__ import annotations

import math

import numpy as np
import torch

from windswarm.swarm.config import SwarmConfig


def lattice(side: int, spacing: float, dtype: torch.dtype = torch.float64) -> torch.Tensor:
    """Offsets of an ``side x side`` lattice from its lower-left robot.

    Returns
    -------
    Tensor, shape (side^2, 2)
        ``spacing * (col, row)`` for robot ``row * side + col``, m.
    """
    idx = torch.arange(side, dtype=dtype)
    row, col = torch.meshgrid(idx, idx, indexing="ij")
    return spacing * torch.stack([col.reshape(-1), row.reshape(-1)], dim=-1)


class Targets:
    """Desired trajectories of E formations, tabulated at the control steps.

    Parameters
    ----------
    start : Tensor, shape (E, n, 2)
        Lattice positions at t = 0, m.
    angles : sequence of float, length E
        Heading (``line``) or start phase (``circle``) of each environment, rad.
    cfg : SwarmConfig
        Gives ``target``, ``target_speed`` (m/s), ``target_radius`` (m), ``dt`` (s) and
        ``episode_steps``; the tables hold steps 0 .. episode_steps.
    """

    def __init__(self, start: torch.Tensor, angles: list[float], cfg: SwarmConfig) -> None:
        self.start = start
        tau = torch.arange(cfg.episode_steps + 1, dtype=start.dtype) * cfg.dt  # (T+1,) s
        # one table per environment, each from the same ops on a (T+1,) tensor, so an
        # environment's targets are bitwise the same whatever batch it runs in
        args = (cfg.target, cfg.target_speed, cfg.target_radius)
        rows = [self._table(*args, angle, tau) for angle in angles]
        table = torch.stack(rows).to(start.device)  # (E, T+1, 3, 2)
        self.offset, self.velocity, self.acceleration = table.unbind(dim=2)  # (E, T+1, 2)
        # the same numbers step-major, (T+1, 3, E, 1, 2), so that a step's rows are one index
        self._by_step = table.permute(1, 2, 0, 3).unsqueeze(3).contiguous()
        # for the simulator: component-major, (T+1, 3, 2, E, 1) and (2, E, n)
        host_table = table.permute(1, 2, 3, 0).unsqueeze(-1).cpu().numpy()
        self._host = (
            np.ascontiguousarray(host_table),
            np.ascontiguousarray(start.permute(2, 0, 1).cpu().numpy()),
        )

    @staticmethod
    def _table(kind: str, speed: float, radius: float, angle: float, tau: torch.Tensor):
        zeros = torch.zeros(tau.shape[0], 2, dtype=tau.dtype)
        if kind == "station":
            return torch.stack([zeros, zeros, zeros], dim=1)
        if kind == "line":
            heading = torch.tensor([math.cos(angle), math.sin(angle)], dtype=tau.dtype)
            vel = speed * heading.expand(tau.shape[0], 2)
            return torch.stack([tau[:, None] * vel, vel, zeros], dim=1)
        omega = speed / radius  # rad/s
        phase = angle + omega * tau
        unit = torch.stack([torch.cos(phase), torch.sin(phase)], dim=-1)  # centre -> r_d
        unit0 = torch.tensor([math.cos(angle), math.sin(angle)], dtype=tau.dtype)
        tangent = torch.stack([-unit[:, 1], unit[:, 0]], dim=-1)
        return torch.stack(
            [radius * (unit - unit0), speed * tangent, -(omega * speed) * unit], dim=1
        )

    def at(self, step: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``r_d`` (E, n, 2) in m, ``v_d`` (E, 1, 2) in m/s and ``a_d`` (E, 1, 2) in m s-2."""
        offset, velocity, acceleration = self._by_step[step].unbind(0)
        return self.start + offset, velocity, acceleration

    def at_host(self, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` as host arrays, component first as the simulator's: ``r_d``
        (2, E, n), ``v_d`` and ``a_d`` (2, E, 1); the same numbers."""
        by_step, start = self._host
        offset, velocity, acceleration = by_step[step]
        return start + offset, velocity, acceleration
