"""Robot dynamics (:mod:`windswarm.swarm.dynamics`)
================================================

Point-mass robots, ``m r'' = u + f_drag`` (paper eq. newton), with the drag of the wind
relative to the robot, ``f_drag = 0.5 rho C_d A |w - v| (w - v)`` (paper eq. drag, with
the relative wind as the authors ran it).

A control step of length ``dt`` is split into ``N`` explicit (forward) Euler substeps of
``h = dt / N``: position first, with the substep's starting velocity,

    r_{j+1} = r_j + h v_j,    v_{j+1} = v_j + h a_j.

Summing, after the step

    v_N = v_0 + h sum_j a_j,
    r_N = r_0 + dt v_0 + h^2 sum_j (N - 1 - j) a_j,

and with an acceleration held over the step (``a_j = a``) this is the closed form of
:func:`euler_held`: ``r_N = r_0 + dt v_0 + c_N dt^2 a`` with ``c_N = (N - 1) / (2 N)``.

Norms are written out component by component (no reductions), so that an element's
value never depends on the size of the batch it sits in.

.. autosummary::

   drag_force          f_drag of a relative wind, N
   magnitude           |v| of 2-D vectors, for tensors and host arrays
   sqrt                square root with torch's rounding, for tensors and host arrays
   euler_held          N substeps with a held acceleration, in closed form
   euler_substep       one substep
   held_position_factor  c_N
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
import torch

Array = TypeVar("Array", torch.Tensor, np.ndarray)  # the simulator runs on ndarrays


def drag_force(rel_wind: Array, drag_factor: float, axis: int = -1) -> Array:
    """Drag of the relative wind ``w - v``.

    Parameters
    ----------
    rel_wind : Tensor or ndarray, shape (..., 2), or (2, ...) with ``axis=0``
        Wind velocity minus robot velocity, m/s.
    drag_factor : float
        ``0.5 rho C_d A``, kg m-1.
    axis : {-1, 0}
        The axis of the two components (0: the simulator's component-first arrays).

    Returns
    -------
    Tensor or ndarray, the shape of ``rel_wind``
        ``drag_factor |w - v| (w - v)``, N; the same bits for either layout and type.
    """
    speed = magnitude(rel_wind, axis)
    if axis == 0:
        return (drag_factor * speed) * rel_wind
    return (drag_factor * speed)[..., None] * rel_wind


def magnitude(vectors: Array, axis: int = -1) -> Array:
    """``|v|`` of 2-D vectors, the components written out (no reduction) and torch's
    square root: an element's value never depends on its batch or its array type.

    Parameters
    ----------
    vectors : Tensor or ndarray, shape (..., 2), or (2, ...) with ``axis=0``
    axis : {-1, 0}
        The axis of the two components.
    """
    sq = vectors * vectors  # one product for both squares
    return sqrt(sq[0] + sq[1]) if axis == 0 else sqrt(sq[..., 0] + sq[..., 1])


def sqrt(x: Array) -> Array:
    """Square root as torch rounds it, of a tensor or a host array alike.

    torch's vectorised float64 square root is not correctly rounded everywhere (1 ulp off
    on about 1 % of values with torch 2.13 on AVX2) and NumPy's is; the simulator keeps
    torch's, so that its host arrays hold the bits its results were made with.
    """
    if isinstance(x, np.ndarray):
        return torch.sqrt(torch.from_numpy(x)).numpy()
    return torch.sqrt(x)


def held_position_factor(substeps: int) -> float:
    """``c_N = (N - 1) / (2 N)``: weight of ``dt^2 a`` in the position after N substeps."""
    return (substeps - 1) / (2 * substeps)


def euler_held(r: Array, v: Array, a: Array, dt: float, substeps: int) -> tuple[Array, Array]:
    """Advance ``substeps`` explicit-Euler substeps with the acceleration held constant.

    Parameters
    ----------
    r, v : Tensor or ndarray, shape (..., 2)
        Position (m) and velocity (m/s) at the start of the step.
    a : Tensor or ndarray, shape (..., 2)
        Acceleration held over the step, m s-2.
    dt : float
        Control step, s.
    substeps : int
        Number N of substeps.

    Returns
    -------
    r, v : Tensor or ndarray
        State after the step; equal, up to rounding, to ``substeps`` calls of
        :func:`euler_substep` with ``h = dt / substeps``.
    """
    return r + dt * v + (held_position_factor(substeps) * dt**2) * a, v + dt * a


def euler_substep(r: Array, v: Array, a: Array, h: float) -> tuple[Array, Array]:
    """One forward-Euler substep of length ``h`` (s): position with the old velocity."""
    return r + h * v, v + h * a
