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

import numpy as np
import torch

from windswarm.swarm.dynamics import Array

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
    """

    def __init__(
        self,
        generators: list[torch.Generator],
        n: int,
        std: tuple[float, float, float],
    ) -> None:
        self.generators, self.n = generators, n
        pos, vel, pres = std
        self.std = np.array([pos, pos, vel, vel, pres], dtype=np.float64)
        self.enabled = max(std) > 0
        self._buffer = np.empty(0)
        self._next = CHUNK_STEPS

    def restart(self) -> None:
        """Start a new episode: the next draw begins a fresh chunk."""
        self._next = CHUNK_STEPS

    def draw(self) -> np.ndarray | None:
        """Noise of one step, shape (5, E, n): x, y (m), vx, vy (m/s), p (Pa); None if off.

        A host array, component first as the simulator's (:mod:`windswarm.swarm.env`): a
        view of the stream's buffer, overwritten when the next chunk is drawn."""
        if not self.enabled:
            return None
        if self._next == CHUNK_STEPS:
            # (steps, component, environment, robot): each step's noise is one plane per
            # component, the layout of the simulator's arrays
            E = len(self.generators)
            if self._buffer.shape != (CHUNK_STEPS, 5, E, self.n):
                self._buffer = np.empty((CHUNK_STEPS, 5, E, self.n))
            for e, g in enumerate(self.generators):
                draw = torch.randn(CHUNK_STEPS, self.n, 5, generator=g)  # float32: 5x faster
                self._buffer[:, :, e] = draw.numpy().transpose(0, 2, 1)
            self._buffer *= self.std[:, None, None]
            self._next = 0
        out = self._buffer[self._next]
        self._next += 1
        return out


def pressure(
    model: str, static: Array, rel_wind: Array, air_density: float, axis: int = -1
) -> Array:
    """Noise-free reading of the pressure sensor.

    Parameters
    ----------
    model : {"static", "dynamic"}
        ``static``: the flow's pressure; ``dynamic``: ``0.5 rho |w - v|^2``.
    static : Tensor or ndarray, shape (E, n)
        Flow pressure at the robots, Pa.
    rel_wind : Tensor or ndarray, shape (E, n, 2), or (2, E, n) with ``axis=0``
        Wind minus robot velocity, m/s.
    air_density : float
        rho, kg m-3.
    axis : {-1, 0}
        The axis of the two components of ``rel_wind``.

    Returns
    -------
    Tensor or ndarray, shape (E, n)
        Pressure, Pa.
    """
    if model == "static":
        return static
    w_x, w_y = (rel_wind[0], rel_wind[1]) if axis == 0 else (rel_wind[..., 0], rel_wind[..., 1])
    return 0.5 * air_density * (w_x**2 + w_y**2)
