"""The controller interface, its registry and the classical built-ins (private)
==============================================================================

Their public home is :mod:`windswarm.swarm.controllers`, which re-exports every name here
(and whose docstring describes them). They live apart so that
:mod:`windswarm.swarm.estimators`, whose classes subclass these, imports them without
importing :mod:`~windswarm.swarm.controllers`, which imports the estimators so that they
register: no import cycle.
"""

from __future__ import annotations

import math
import re

import torch

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import Observation, SwarmEnv

# the module the classes below are documented, pickled and listed as built-ins under
PUBLIC_MODULE = "windswarm.swarm.controllers"

NAME = re.compile(r"^[a-z][a-z0-9_]*$")


class CompensationController:
    """Interface of a compensation controller.

    ``reset(env)`` is called after ``env.reset()`` at the start of every episode;
    ``controller(obs)`` then returns the compensation force for the next step.

    Attributes
    ----------
    name : str
        Method name in evaluation files and tables (class attribute; default: the class
        name).
    label : str
        Row label in tables and figures (default: ``name``).
    learned : bool
        Whether this is a trained policy (the statistics group learned methods by seed);
        declared by the class, False by default.
    state_prev_compensation : bool
        Whether it needs the state with the previous compensation appended.
    """

    name = "base"
    label = ""
    learned = False
    state_prev_compensation = False

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in cls.__dict__:
            cls.name = cls.__name__
        if "label" not in cls.__dict__:
            cls.label = ""

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> CompensationController:
        """The controller with its settings from ``cfg`` (default: ``cls()``)."""
        return cls()

    @property
    def display_label(self) -> str:
        """``label``, or ``name`` where the class gives none."""
        return self.label or self.name

    def reset(self, env: SwarmEnv) -> None:
        """Start an episode in ``env`` (read its settings; clear internal state)."""
        self.bound = env.force_bound  # N, per axis

    def __call__(self, obs: Observation) -> torch.Tensor:
        """Compensation force, Tensor (E, n, 2), N."""
        raise NotImplementedError


def register_controller(cls: type[CompensationController]) -> type[CompensationController]:
    """Class decorator: make ``cls`` selectable by ``cls.name`` (built-ins and plug-ins).

    A name must be lower case (``[a-z][a-z0-9_]*``) and not taken by another class.
    """
    if not (isinstance(cls, type) and issubclass(cls, CompensationController)):
        raise TypeError(f"{cls!r} is not a CompensationController subclass")
    if not NAME.match(cls.name):
        raise ValueError(f"controller name {cls.name!r}: use lower case, digits and _")
    if CONTROLLERS.get(cls.name, cls) is not cls:
        raise ValueError(f"controller name {cls.name!r} is taken by {CONTROLLERS[cls.name]}")
    CONTROLLERS[cls.name] = cls
    return cls


# registered name -> class; the built-ins register below
CONTROLLERS: dict[str, type[CompensationController]] = {}


@register_controller
class TrackingOnly(CompensationController):
    """No compensation: the trajectory-tracking controller alone."""

    name = "tracking"
    label = "Only trajectory tracking"

    def __call__(self, obs: Observation) -> torch.Tensor:
        return torch.zeros_like(obs.positions)


@register_controller
class DisturbanceObserver(CompensationController):
    """One-step disturbance observer, a classical baseline the paper did not run.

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
    label = "Disturbance observer"

    def __init__(self, cutoff_hz: float | None = None) -> None:
        self.cutoff_hz = cutoff_hz

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> DisturbanceObserver:
        return cls(cfg.observer_cutoff_hz)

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
        # f_c[t] is remembered as applied (clipped): the next estimate subtracts it
        self.previous = self.command(obs).clamp(-self.bound, self.bound)
        return self.previous

    def command(self, obs: Observation) -> torch.Tensor:
        """The force to apply before clipping, N: ``-g`` (subclasses change this only)."""
        return -self.estimate


@register_controller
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
    label = "Integral (PID)"

    def __init__(self, gain: float) -> None:
        self.gain = gain

    @classmethod
    def from_config(cls, cfg: SwarmConfig) -> IntegralController:
        return cls(cfg.integral_gain)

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


@register_controller
class Oracle(CompensationController):
    """Cancels the true drag of the coming step, clipped to the bound (privileged).

    It reads the drag from the environment's true state, so with the drag held over
    the step (``drag_update="step"``) and within the bound it cancels it exactly; with
    ``drag_update="substep"`` it cancels the drag at the step's start.
    """

    name = "oracle"
    label = "Oracle (true drag)"

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.env = env

    def __call__(self, obs: Observation) -> torch.Tensor:
        return (-self.env.drag).clamp(-self.bound, self.bound)


# documented and pickled as windswarm.swarm.controllers.X, and counted there as built-ins
for _public in (
    CompensationController,
    register_controller,
    TrackingOnly,
    DisturbanceObserver,
    IntegralController,
    Oracle,
):
    _public.__module__ = PUBLIC_MODULE
del _public
