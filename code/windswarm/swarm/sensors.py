"""Sensors (:mod:`windswarm.swarm.sensors`)
=======================================

Each robot measures its position, its velocity and a pressure, each with zero-mean
Gaussian noise, independent per component and per step. The pressure is either the
flow's static pressure sampled from the dataset (the paper's text) or the dynamic
pressure ``0.5 rho |w - v|^2`` of the relative wind (what the authors' code measured).

Noise is drawn from one ``torch.Generator`` per environment, a chunk of steps at a
time, so an environment's noise does not depend on the batch it runs in. The draws
are standard normals scaled by the standard deviations, so two noise settings see the
same underlying numbers.

.. autosummary::

   NoiseStream   per-environment Gaussian noise for (x, y, vx, vy, p)
   pressure      the measured quantity of the pressure sensor, Pa
"""

from __future__ import annotations

import torch

CHUNK_STEPS = 64  # steps of noise drawn per refill; fixed so streams are batch-independent


class NoiseStream:
    """Sensor noise of E environments, one generator each.

    Parameters
    ----------
    generators : list of torch.Generator, length E
        One CPU generator per environment.
    n : int
        Robots per environment.
    std : tuple of float
        Standard deviations of position (m), velocity (m/s) and pressure (Pa).
    device : torch.device
        Where the noise is returned.
    """

    def __init__(
        self,
        generators: list[torch.Generator],
        n: int,
        std: tuple[float, float, float],
        device: torch.device,
    ) -> None:
        self.generators, self.n, self.device = generators, n, device
        pos, vel, pres = std
        self.std = torch.tensor([pos, pos, vel, vel, pres], dtype=torch.float64, device=device)
        self.enabled = max(std) > 0
        self._buffer = torch.empty(0)
        self._next = CHUNK_STEPS

    def restart(self) -> None:
        """Start a new episode: the next draw begins a fresh chunk."""
        self._next = CHUNK_STEPS

    def draw(self) -> torch.Tensor | None:
        """Noise of one step, shape (E, n, 5): x, y (m), vx, vy (m/s), p (Pa); None if off."""
        if not self.enabled:
            return None
        if self._next == CHUNK_STEPS:
            chunk = [
                torch.randn(CHUNK_STEPS, self.n, 5, generator=g)  # float32: 5x faster
                for g in self.generators
            ]
            self._buffer = torch.stack(chunk, dim=1).to(self.device, torch.float64) * self.std
            self._next = 0
        out = self._buffer[self._next]
        self._next += 1
        return out


def pressure(
    model: str, static: torch.Tensor, rel_wind: torch.Tensor, air_density: float
) -> torch.Tensor:
    """Noise-free reading of the pressure sensor.

    Parameters
    ----------
    model : {"static", "dynamic"}
        ``static``: the flow's pressure; ``dynamic``: ``0.5 rho |w - v|^2``.
    static : Tensor, shape (E, n)
        Flow pressure at the robots, Pa.
    rel_wind : Tensor, shape (E, n, 2)
        Wind minus robot velocity, m/s.
    air_density : float
        rho, kg m-3.

    Returns
    -------
    Tensor, shape (E, n)
        Pressure, Pa.
    """
    if model == "static":
        return static
    return 0.5 * air_density * (rel_wind[..., 0] ** 2 + rel_wind[..., 1] ** 2)
