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
   euler_held          N substeps with a held acceleration, in closed form
   euler_substep       one substep
   held_position_factor  c_N
"""

from __future__ import annotations

import torch


def drag_force(rel_wind: torch.Tensor, drag_factor: float) -> torch.Tensor:
    """Drag of the relative wind ``w - v``.

    Parameters
    ----------
    rel_wind : Tensor, shape (..., 2)
        Wind velocity minus robot velocity, m/s.
    drag_factor : float
        ``0.5 rho C_d A``, kg m-1.

    Returns
    -------
    Tensor, shape (..., 2)
        ``drag_factor |w - v| (w - v)``, N.
    """
    sq_x, sq_y = (rel_wind * rel_wind).unbind(-1)  # one product for both squares
    speed = torch.sqrt(sq_x + sq_y)
    return (drag_factor * speed).unsqueeze(-1) * rel_wind


def held_position_factor(substeps: int) -> float:
    """``c_N = (N - 1) / (2 N)``: weight of ``dt^2 a`` in the position after N substeps."""
    return (substeps - 1) / (2 * substeps)


def euler_held(
    r: torch.Tensor, v: torch.Tensor, a: torch.Tensor, dt: float, substeps: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Advance ``substeps`` explicit-Euler substeps with the acceleration held constant.

    Parameters
    ----------
    r, v : Tensor, shape (..., 2)
        Position (m) and velocity (m/s) at the start of the step.
    a : Tensor, shape (..., 2)
        Acceleration held over the step, m s-2.
    dt : float
        Control step, s.
    substeps : int
        Number N of substeps.

    Returns
    -------
    r, v : Tensor
        State after the step; equal, up to rounding, to ``substeps`` calls of
        :func:`euler_substep` with ``h = dt / substeps``.
    """
    return r + dt * v + (held_position_factor(substeps) * dt**2) * a, v + dt * a


def euler_substep(
    r: torch.Tensor, v: torch.Tensor, a: torch.Tensor, h: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """One forward-Euler substep of length ``h`` (s): position with the old velocity."""
    return r + h * v, v + h * a
