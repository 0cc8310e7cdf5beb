"""Compensation controllers (:mod:`windswarm.swarm.controllers`)
=============================================================

A compensation controller maps an :class:`~windswarm.swarm.env.Observation` (features
and kNN graph) to a force ``f_c`` of shape (E, n, 2) in newtons, within ``±force_bound``
per axis; the robot applies ``u = u_tt + f_c``. Learned policies implement the same two
methods. All classical controllers here are per robot and ignore the graph.

.. autosummary::

   CompensationController   the interface: reset(env), __call__(obs)
   TrackingOnly             f_c = 0 (the paper's baseline)
   DisturbanceObserver      one-step disturbance observer, optional low-pass (= INDI)
   IntegralController       integral action on the tracking error (PD + this = PID)
   Oracle                   cancels the true drag within the bound (privileged)
   make_controller          the controller named by ``SwarmConfig.controller``
"""

from __future__ import annotations

import math

import torch

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import Observation, SwarmEnv


class CompensationController:
    """Interface of a compensation controller.

    ``reset(env)`` is called after ``env.reset()`` at the start of every episode;
    ``controller(obs)`` then returns the compensation force for the next step.
    """

    name = "base"

    def reset(self, env: SwarmEnv) -> None:
        """Start an episode in ``env`` (read its settings; clear internal state)."""
        self.bound = env.force_bound  # N, per axis

    def __call__(self, obs: Observation) -> torch.Tensor:
        """Compensation force, Tensor (E, n, 2), N."""
        raise NotImplementedError


class TrackingOnly(CompensationController):
    """No compensation: the trajectory-tracking controller alone."""

    name = "tracking"

    def __call__(self, obs: Observation) -> torch.Tensor:
        return torch.zeros_like(obs.positions)


class DisturbanceObserver(CompensationController):
    """One-step disturbance observer (REFERENCE.md section 6).

    The disturbance force of the last step is what the measured velocity change does not
    explain, ``f_hat[t] = m (v~[t] - v~[t-1]) / dt - u[t-1]``, and ``u[t-1] = u_tt[t-1] +
    f_c[t-1]``. By eq. sim this is ``f_hat = -(m / dt) e_v - f_c[t-1]``, computed from the
    state. The estimate is optionally low-pass filtered, ``g += alpha (f_hat - g)`` with
    ``alpha = 1 - exp(-2 pi f_cut dt)``, and compensated, ``f_c = clip(-g)``.

    Parameters
    ----------
    cutoff_hz : float, optional
        Cut-off frequency of the filter, Hz; None: no filter (alpha = 1).
    """

    name = "observer"

    def __init__(self, cutoff_hz: float | None = None) -> None:
        self.cutoff_hz = cutoff_hz

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.mass, self.dt = env.cfg.mass, env.cfg.dt
        self.alpha = 1.0
        if self.cutoff_hz is not None:
            self.alpha = 1.0 - math.exp(-2 * math.pi * self.cutoff_hz * self.dt)
        self.estimate: torch.Tensor | None = None  # g, N
        self.previous: torch.Tensor | None = None  # f_c[t-1], N

    def __call__(self, obs: Observation) -> torch.Tensor:
        e_v = obs.features[..., 2:4]  # m/s
        if self.previous is None:
            self.previous = torch.zeros_like(e_v)
            self.estimate = torch.zeros_like(e_v)
        f_hat = -(self.mass / self.dt) * e_v - self.previous
        self.estimate = self.estimate + self.alpha * (f_hat - self.estimate)
        self.previous = (-self.estimate).clamp(-self.bound, self.bound)
        return self.previous


class IntegralController(CompensationController):
    """Integral action on the measured tracking error.

    ``f_c = m K_i sum_t (r_d - r~)[t] dt``: with the PD tracking law this is a PID, which
    removes the steady part of the drag. The integral is clamped so that ``f_c`` stays
    within the bound (no wind-up).

    Parameters
    ----------
    gain : float
        K_i, s-3 (acceleration units). Closed-loop stable for K_i < Kp Kd.
    """

    name = "integral"

    def __init__(self, gain: float) -> None:
        self.gain = gain

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.scale = env.cfg.mass * self.gain  # N per (m s)
        self.dt = env.cfg.dt
        self.integral: torch.Tensor | None = None  # m s

    def __call__(self, obs: Observation) -> torch.Tensor:
        if self.integral is None:
            self.integral = torch.zeros_like(obs.tracking_error)
        self.integral = self.integral + self.dt * obs.tracking_error
        if self.scale > 0:
            limit = self.bound / self.scale
            self.integral = self.integral.clamp(-limit, limit)
        return self.scale * self.integral


class Oracle(CompensationController):
    """Cancels the true drag of the coming step, clipped to the bound (privileged).

    It reads the drag from the environment's true state, so with the drag held over
    the step (``drag_update="step"``) and within the bound it cancels it exactly; with
    ``drag_update="substep"`` it cancels the drag at the step's start.
    """

    name = "oracle"

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.env = env

    def __call__(self, obs: Observation) -> torch.Tensor:
        return (-self.env.drag).clamp(-self.bound, self.bound)


def make_controller(cfg: SwarmConfig) -> CompensationController:
    """The classical controller named by ``cfg.controller``, with its settings from ``cfg``."""
    if cfg.controller == "tracking":
        return TrackingOnly()
    if cfg.controller == "observer":
        return DisturbanceObserver(cfg.observer_cutoff_hz)
    if cfg.controller == "integral":
        return IntegralController(cfg.integral_gain)
    return Oracle()
