"""Swarm configuration (:mod:`windswarm.swarm.config`)
===================================================

:class:`SwarmConfig` holds every setting of the simulator, the sensors, the state and
reward, and the classical controllers. Its fields are the keys of the ``swarm``
section of a profile (``config/schema/swarm.yaml``); build it from a loaded profile
with ``windswarm.config.section(config, "swarm", SwarmConfig)``.

Where the paper's text and the code the authors ran disagree, the default follows the
paper and the other value is one setting away (docs/fidelity.md):

==========================  ======================  ==========================
setting                     paper text (default)    code-as-run
==========================  ======================  ==========================
sensor noise (m, m/s, Pa)   0.001, 0.001, 0.1       0.1, 0.1, 1.0
``pressure_model``          ``static`` (flow p)     ``dynamic`` (0.5 rho |w-v|^2)
``reward_norm``             ``l1``, beta            ``l2`` (and a 1000 scale)
==========================  ======================  ==========================
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

TARGETS = ("station", "line", "circle")
DRAG_UPDATES = ("step", "substep")
PRESSURE_MODELS = ("static", "dynamic")
PREDICTIONS = ("paper", "substep")
PREDICTION_STATES = ("measured", "true_state")
REWARD_NORMS = ("l1", "l2")

# The built-in compensation controllers, in the order they register (swarm/controllers.py,
# swarm/estimators.py): the one list of their names. rules/common.smk reads it, and
# tests/test_imports.py checks it against the registry and config/schema/*.yaml.
BUILTIN_CONTROLLERS = (
    "tracking",
    "observer",
    "integral",
    "oracle",
    "residual",
    "decoded_tracking",
    "extrapolating",
    "lowpass_observer",
    "fused_observer",
)
# a controller of your own: "package.module:Class" or "path/to/file.py:Class"
# a dotted module, or a .py file whose path may hold spaces
IMPORT_PATH = re.compile(r"^(?P<module>[^:\s]+|[^:]+\.py):(?P<attr>[A-Za-z_][A-Za-z0-9_]*)$")

# (position m, velocity m/s, pressure Pa) standard deviations of the sensor noise
NOISE_PRESETS: dict[str, tuple[float, float, float]] = {
    "paper": (0.001, 0.001, 0.1),
    "mid": (0.01, 0.01, 0.3),  # between the two, where the classical estimators separate
    "code": (0.1, 0.1, 1.0),
    "none": (0.0, 0.0, 0.0),
}


@dataclass
class SwarmConfig:
    """Settings of :class:`windswarm.swarm.SwarmEnv` and its controllers."""

    # Team and task
    n: int = 25
    """Robots per team; a perfect square s^2 (an s x s lattice)."""
    k: int = 12
    """Neighbours per robot in the kNN graph; k >= n - 1 means all other robots."""
    spacing: float = 0.8
    """Lattice spacing, m."""
    target: str = "station"
    """Desired trajectory: ``station`` (hold the start lattice), ``line`` or ``circle``."""
    target_speed: float = 0.5
    """Speed of the moving formation (``line``, ``circle``), m/s."""
    target_radius: float = 2.0
    """Radius of the path of the ``circle`` target, m."""

    # Robot and air
    mass: float = 0.3
    """Robot mass m, kg."""
    radius: float = 0.1
    """Robot radius, m; the drag area is A = pi radius^2."""
    drag_coefficient: float = 0.47
    """Drag coefficient C_d of the sphere, dimensionless."""
    air_density: float = 1.184
    """Air density rho, kg m-3."""

    # Time stepping
    dt: float = 1.0 / 15.0
    """Control step (the paper's Delta tau), s."""
    substeps: int = 10
    """Explicit-Euler substeps per control step; the action is held over the step."""
    episode_steps: int = 900
    """Control steps per episode (900 x 1/15 s = 60 s)."""
    drag_update: str = "step"
    """``step``: drag from the wind at the step's start, held with the action (code-as-run);
    ``substep``: wind re-sampled and drag re-evaluated at every substep."""

    # Trajectory tracking
    kp: float = 2.0
    """Proportional gain of the tracking law, s-2 (acceleration units; force = m * ...)."""
    kd: float = 2.0
    """Derivative gain of the tracking law, s-1 (acceleration units)."""

    # Sensors
    noise_position: float = 0.001
    """Standard deviation of the position noise, m (code-as-run 0.1)."""
    noise_velocity: float = 0.001
    """Standard deviation of the velocity noise, m/s (code-as-run 0.1)."""
    noise_pressure: float = 0.1
    """Standard deviation of the pressure noise, Pa (code-as-run 1.0)."""
    pressure_model: str = "static"
    """``static``: the flow's pressure from the dataset (paper); ``dynamic``: the dynamic
    pressure 0.5 rho |w - v|^2 of the relative wind (code-as-run)."""

    # State and reward
    prediction: str = "paper"
    """Disturbance-free prediction x_sim: ``paper`` (one Euler step, eq. sim) or
    ``substep`` (the simulator's own substep scheme, so calm air gives e = 0 exactly)."""
    prediction_state: str = "measured"
    """State x_sim starts from: the previous ``measured`` state (what a robot has; the
    paper) or the previous true state, ``true_state`` (code-as-run: e then holds only the
    present step's sensor noise besides the disturbance)."""
    state_prev_compensation: bool = False
    """Append the previous compensation force (N) to s_i: 9 features instead of 7."""
    reward_norm: str = "l1"
    """Norm of the weighted displacement in the reward, ``l1`` (paper) or ``l2``."""
    reward_scale: float = 1.0
    """Factor of the reward, dimensionless (code-as-run: 1000 with ``l2``)."""
    reward_weights: tuple[float, float, float, float] = (1.0, 1.0, 10.0, 10.0)
    """beta, weights of e = (e_x, e_y, e_vx, e_vy), s^0 and s (per m and per m/s)."""

    # Compensation
    force_bound_wind: float = 15.0
    """Wind speed whose drag sets the per-axis compensation bound, m/s."""
    controller: str = "tracking"
    """Compensation controller of ``windswarm rollout``: a registered name (``tracking``
    (none), ``observer``, ``integral``, ``oracle``) or ``package.module:Class``
    (:mod:`windswarm.swarm.controllers`)."""
    observer_cutoff_hz: float | None = None
    """Cut-off of the observer's first-order low-pass filter, Hz; None: no filter."""
    integral_gain: float = 1.0
    """Integral gain K_i of the ``integral`` controller, s-3 (acceleration units)."""

    def __post_init__(self) -> None:
        self.reward_weights = tuple(float(b) for b in self.reward_weights)
        _check_choice("target", self.target, TARGETS)
        _check_choice("drag_update", self.drag_update, DRAG_UPDATES)
        _check_choice("pressure_model", self.pressure_model, PRESSURE_MODELS)
        _check_choice("prediction", self.prediction, PREDICTIONS)
        _check_choice("prediction_state", self.prediction_state, PREDICTION_STATES)
        _check_choice("reward_norm", self.reward_norm, REWARD_NORMS)
        check_controller_spec(self.controller)
        if self.n < 1 or math.isqrt(self.n) ** 2 != self.n:
            raise ValueError(f"swarm.n = {self.n}: must be a perfect square (s x s lattice)")
        for name in ("k", "substeps", "episode_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"swarm.{name} = {getattr(self, name)}: must be >= 1")
        positive = ("spacing", "mass", "radius", "air_density", "dt", "force_bound_wind")
        for name in (*positive, "reward_scale"):
            if not getattr(self, name) > 0:
                raise ValueError(f"swarm.{name} = {getattr(self, name)}: must be > 0")
        nonnegative = ("target_speed", "target_radius", "drag_coefficient", "kp", "kd")
        nonnegative += ("noise_position", "noise_velocity", "noise_pressure", "integral_gain")
        for name in nonnegative:
            if getattr(self, name) < 0:
                raise ValueError(f"swarm.{name} = {getattr(self, name)}: must be >= 0")
        if self.target == "circle" and not self.target_radius > 0:
            raise ValueError("swarm.target_radius must be > 0 for the circle target")
        if self.observer_cutoff_hz is not None and not self.observer_cutoff_hz > 0:
            raise ValueError(f"swarm.observer_cutoff_hz = {self.observer_cutoff_hz}: must be > 0")
        if len(self.reward_weights) != 4 or min(self.reward_weights) < 0:
            raise ValueError(
                f"swarm.reward_weights = {list(self.reward_weights)}: need 4 weights >= 0"
            )

    @property
    def side(self) -> int:
        """Robots per lattice side, s = sqrt(n)."""
        return math.isqrt(self.n)

    @property
    def drag_factor(self) -> float:
        """0.5 rho C_d A, so that f_drag = drag_factor |w - v| (w - v); kg m-1."""
        return 0.5 * self.air_density * self.drag_coefficient * math.pi * self.radius**2

    @property
    def force_bound(self) -> float:
        """Per-axis bound of the compensation force, N: the drag of ``force_bound_wind``."""
        return self.drag_factor * self.force_bound_wind**2

    def with_noise(self, preset: str) -> SwarmConfig:
        """A copy with the sensor noise of ``preset`` (``paper``, ``mid``, ``code`` or ``none``)."""
        _check_choice("noise preset", preset, tuple(NOISE_PRESETS))
        pos, vel, pres = NOISE_PRESETS[preset]
        return replace(self, noise_position=pos, noise_velocity=vel, noise_pressure=pres)


def check_controller_spec(spec: str, key: str = "swarm.controller") -> None:
    """Check that ``spec`` is a built-in controller name or has the form ``module:Class``.

    The form only: the import (and the lookup of a name) waits for
    :func:`windswarm.swarm.controllers.resolve_controller`, so a profile can be checked
    without importing the simulator or the code it names.
    """
    if spec in BUILTIN_CONTROLLERS or (isinstance(spec, str) and IMPORT_PATH.match(spec)):
        return
    raise ValueError(
        f"{key} = {spec!r}: unknown, choose one of {', '.join(BUILTIN_CONTROLLERS)} "
        "or an import path package.module:Class"
    )


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"swarm.{name} = {value!r}: unknown, choose one of {', '.join(choices)}")
