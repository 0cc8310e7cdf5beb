"""Classical estimators beyond the observer (:mod:`windswarm.swarm.estimators`)
===========================================================================

Memoryless and one-step-memory compensators that read only what a robot (and, for the
fused observer, its neighbours) measures: the baselines of issues 23 and 24. Each is a
registered built-in :class:`~windswarm.swarm.controllers.CompensationController`, so
``windswarm evaluate --method residual`` runs it with its default constants; the
constants chosen on the validation fields at each noise level are in
``runs/default/results/baselines/`` (:mod:`windswarm.evaluation.baselines`).

*What the state decodes.* With the drag held over the step, the control step's ``N``
explicit-Euler substeps give ``r[t] = r[t-1] + dt v[t-1] + c_N dt^2 a`` and
``v[t] = v[t-1] + dt a`` with ``a = (u_tt + f_c + f_drag) / m`` and
``c_N = (N - 1) / (2 N)`` (:mod:`windswarm.swarm.dynamics`). The paper's prediction is
one Euler step without the disturbance, ``x_sim[t] = (r~ + dt v~, v~ + (dt/m) u_tt)[t-1]``
(:mod:`windswarm.swarm.env`). Without noise, ``e = x_sim[t] - x~[t]`` is therefore

    e_v = -(dt / m) eps,                  eps = f_c[t-1] + f_drag[t-1]  (the residual),
    e_r = -(c_N dt^2 / m) (u_tt[t-1] + eps),

so a robot can read the residual and its own previous tracking force off its state:

    eps_hat  = -(m / dt) e_v,
    u_tt_hat = -(m / (c_N dt^2)) e_r - eps_hat.

With ``swarm.prediction = "substep"`` the prediction uses the same substeps, ``e_r``
loses the ``u_tt`` term and ``u_tt`` cannot be decoded. Sensor noise enters ``e_r``
amplified by ``m / (c_N dt^2)`` (150 N/m at the defaults).

.. autosummary::

   ResidualController      u = -g eps_hat (memoryless feedback of the residual)
   DecodedTracking         u = -g eps_hat + h u_tt_hat - q m v~
   ExtrapolatingObserver   observer + linear extrapolation, d + kappa (d - d_prev)
   LowPassObserver         the observer with its low-pass filter, as its own row
   FusedObserver           own estimate fused with the nearest neighbours', by distance
   decode_state            eps_hat and u_tt_hat from the state
"""

from __future__ import annotations

import torch

from windswarm.swarm._base import (
    CompensationController,
    DisturbanceObserver,
    register_controller,
)
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.dynamics import held_position_factor
from windswarm.swarm.env import Observation, SwarmEnv


def decode_state(
    features: torch.Tensor, mass: float, dt: float, position_factor: float | None
) -> tuple[torch.Tensor, torch.Tensor]:
    """The residual and the previous tracking force decoded from ``e`` (module docstring).

    Parameters
    ----------
    features : Tensor, shape (E, n, F)
        The state ``s_i``; ``e_r = features[..., 0:2]`` (m), ``e_v = features[..., 2:4]``
        (m/s).
    mass : float
        Robot mass m, kg.
    dt : float
        Control step, s.
    position_factor : float or None
        ``c_N dt^2 / m`` (s2 kg-1), the weight of ``u_tt + eps`` in ``e_r``; None where
        the prediction leaves ``u_tt`` out (``prediction = "substep"``): ``u_tt_hat = 0``.

    Returns
    -------
    eps_hat, u_tt_hat : Tensor, shape (E, n, 2)
        ``f_c[t-1] + f_drag[t-1]`` and ``u_tt[t-1]``, N.
    """
    eps_hat = -(mass / dt) * features[..., 2:4]
    if position_factor is None:
        return eps_hat, torch.zeros_like(eps_hat)
    return eps_hat, -features[..., 0:2] / position_factor - eps_hat


def _position_factor(env: SwarmEnv) -> float | None:
    cfg = env.cfg
    if cfg.prediction != "paper":
        return None
    return held_position_factor(cfg.substeps) * cfg.dt**2 / cfg.mass


@register_controller
class ResidualController(CompensationController):
    """Memoryless feedback of the residual decoded from the state (issue 23).

    ``f_c[t] = clip(-g eps_hat[t])`` with ``eps_hat[t] = -(m / dt) e_v[t] = f_c[t-1] +
    f_drag[t-1]`` (noise-free; module docstring). For a slowly varying drag ``d`` the
    loop ``f_c[t] = -g (f_c[t-1] + d)`` settles at ``f_c = -g d / (1 + g)``: the robot
    then feels ``d / (1 + g)``, and the PD's position error is ``1 / (1 + g)`` of tracking
    only's. The loop's pole is ``-g``: stable for ``0 <= g < 1``.

    Parameters
    ----------
    gain : float
        g, dimensionless.
    """

    name = "residual"
    label = "Residual feedback (-g eps)"
    gain_default = 0.98  # the paper-noise validation choice (runs/default/results/baselines)

    def __init__(self, gain: float | None = None) -> None:
        self.gain = self.gain_default if gain is None else float(gain)
        if not 0 <= self.gain < 1:
            raise ValueError(f"residual gain g = {self.gain}: must be in [0, 1) (pole at -g)")

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.mass, self.dt = env.cfg.mass, env.cfg.dt

    def __call__(self, obs: Observation) -> torch.Tensor:
        eps_hat = -(self.mass / self.dt) * obs.features[..., 2:4]  # N
        return (-self.gain * eps_hat).clamp(-self.bound, self.bound)


@register_controller
class DecodedTracking(CompensationController):
    """Residual feedback plus the decoded tracking force (issue 23).

    ``f_c[t] = clip(-g eps_hat + h u_tt_hat - q m v~)``: ``eps_hat`` and ``u_tt_hat =
    u_tt[t-1]`` are decoded from ``e`` (:func:`decode_state`; derivation in the module
    docstring), ``v~`` is the measured velocity of the state. ``h u_tt_hat`` adds ``h``
    times the last tracking force, which raises the PD's gains to about ``(1 + h)`` of
    theirs (one step late), and ``-q m v~`` adds damping. ``h = q = 0`` is
    :class:`ResidualController` exactly. The ``v~`` term is for station keeping (the
    state holds ``v~``, not ``v_d - v~``). Under ``prediction = "substep"`` ``u_tt``
    cannot be decoded and ``u_tt_hat = 0``.

    Parameters
    ----------
    gain : float
        g, dimensionless.
    tracking_gain : float
        h, dimensionless.
    velocity_gain : float
        q, s-1 (``m q v~`` is a force).
    """

    name = "decoded_tracking"
    label = "Decoded tracking (-g eps + h u_tt - q m v)"
    # (g, h, q): the paper-noise validation choice for the position error; for the paper's
    # reward it is (0.9, 0, 1) (runs/default/results/baselines/choices.csv)
    defaults = (0.5, 5.0, 0.0)

    def __init__(
        self,
        gain: float | None = None,
        tracking_gain: float | None = None,
        velocity_gain: float | None = None,
    ) -> None:
        given = (gain, tracking_gain, velocity_gain)
        g, h, q = (d if v is None else float(v) for v, d in zip(given, self.defaults, strict=True))
        if min(g, h, q) < 0:
            raise ValueError(f"decoded_tracking gains (g, h, q) = {(g, h, q)}: must be >= 0")
        self.gain, self.tracking_gain, self.velocity_gain = g, h, q

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.mass, self.dt = env.cfg.mass, env.cfg.dt
        self.position_factor = _position_factor(env)  # s2 kg-1, or None
        self.tracking_hat: torch.Tensor | None = None  # u_tt_hat of the last call, N

    def __call__(self, obs: Observation) -> torch.Tensor:
        eps_hat, self.tracking_hat = decode_state(
            obs.features, self.mass, self.dt, self.position_factor
        )
        v = obs.features[..., 4:6]  # m/s, measured
        f = -self.gain * eps_hat + self.tracking_gain * self.tracking_hat
        f = f - (self.velocity_gain * self.mass) * v
        return f.clamp(-self.bound, self.bound)


@register_controller
class ExtrapolatingObserver(DisturbanceObserver):
    """The one-step observer with a linear extrapolation of its estimate (issue 24).

    The observer's estimate ``d[t]`` is the drag of the step before; the extrapolation
    ``d[t] + kappa (d[t] - d[t-1])`` predicts the coming step's (``kappa = 1``: a
    straight line through the last two). ``f_c = clip(-(d + kappa (d - d_prev)))``;
    ``kappa = 0`` is :class:`~windswarm.swarm.controllers.DisturbanceObserver` exactly.
    The first estimate (no previous one yet) is not extrapolated.

    Parameters
    ----------
    gain : float
        kappa, dimensionless.
    """

    name = "extrapolating"
    label = "Extrapolating observer"
    gain_default = 1.0  # the paper-noise validation choice (runs/default/results/baselines)

    def __init__(self, gain: float | None = None) -> None:
        super().__init__(None)
        self.gain = self.gain_default if gain is None else float(gain)
        if self.gain < 0:
            raise ValueError(f"extrapolation gain kappa = {self.gain}: must be >= 0")

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> ExtrapolatingObserver:
        return cls()

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.last: torch.Tensor | None = None  # d[t-1], N
        self.calls = 0  # the first call sees the reset's e = 0: no estimate yet

    def command(self, obs: Observation) -> torch.Tensor:
        d, last = self.estimate, self.last
        self.calls += 1
        self.last = d if self.calls > 1 else None
        if last is None:
            return -d
        return -(d + self.gain * (d - last))


@register_controller
class LowPassObserver(DisturbanceObserver):
    """The observer with its first-order low-pass filter (issue 24), as its own row.

    ``g += alpha (f_hat - g)``, ``alpha = 1 - exp(-2 pi f_cut dt)``: the filter of
    :class:`~windswarm.swarm.controllers.DisturbanceObserver` with ``cutoff_hz``, with
    the cut-off chosen on the validation fields.

    Parameters
    ----------
    cutoff_hz : float
        f_cut, Hz (> 0).
    """

    name = "lowpass_observer"
    label = "Low-pass observer"
    cutoff_default = 7.0  # Hz, the paper-noise validation choice (the grid's highest)

    def __init__(self, cutoff_hz: float | None = None) -> None:
        cutoff = self.cutoff_default if cutoff_hz is None else float(cutoff_hz)
        if not cutoff > 0:
            raise ValueError(f"low-pass cut-off = {cutoff} Hz: must be > 0")
        super().__init__(cutoff)

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> LowPassObserver:
        return cls()


@register_controller
class FusedObserver(DisturbanceObserver):
    """Own observer estimate fused with the nearest neighbours', weighted by distance.

    Every robot runs the one-step observer; robot ``i`` compensates

        d_i^fused = (d_i + sum_j w_ij d_j) / (1 + sum_j w_ij),
        w_ij = w0 exp(-|r_j - r_i|^2 / l^2),

    over its ``neighbors`` nearest neighbours ``j`` in the kNN graph (measured positions),
    ``f_c = clip(-d^fused)``. The neighbours' ``d_j`` are their own (unfused) estimates,
    what each would broadcast. ``w0 = 0`` is
    :class:`~windswarm.swarm.controllers.DisturbanceObserver` exactly.

    Parameters
    ----------
    weight : float
        w0, the weight of a neighbour at distance 0 relative to the robot's own,
        dimensionless.
    length : float
        l, m.
    neighbors : int, optional
        How many of the graph's neighbours (nearest first); default all ``k``.
    """

    name = "fused_observer"
    label = "Neighbour-fused observer"
    defaults = (0.25, 0.8)  # (w0, l m): see runs/default/results/baselines

    def __init__(
        self, weight: float | None = None, length: float | None = None, neighbors: int | None = None
    ) -> None:
        super().__init__(None)
        self.weight = self.defaults[0] if weight is None else float(weight)
        self.length = self.defaults[1] if length is None else float(length)
        if self.weight < 0 or not self.length > 0:
            raise ValueError(
                f"fused observer (w0, l) = ({self.weight}, {self.length} m): need w0 >= 0, l > 0"
            )
        if neighbors is not None and neighbors < 1:
            raise ValueError(f"fused observer neighbors = {neighbors}: must be >= 1")
        self.neighbors = neighbors

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> FusedObserver:
        return cls()

    def command(self, obs: Observation) -> torch.Tensor:
        own = self.estimate  # (E, n, 2) N
        k = obs.k if self.neighbors is None else min(self.neighbors, obs.k)
        index = obs.neighbors[..., :k]  # (E, n, k)
        rel = obs.rel_pos[..., :k, :]  # (E, n, k, 2) m
        w = self.weight * torch.exp(-(rel * rel).sum(-1) / (self.length * self.length))
        batch = torch.arange(own.shape[0], device=own.device)[:, None, None]
        theirs = own[batch, index]  # (E, n, k, 2) N
        fused = (own + (w[..., None] * theirs).sum(-2)) / (1 + w.sum(-1))[..., None]
        return -fused
