"""Batched robot swarms in wind fields (:mod:`windswarm.swarm`)
============================================================

The simulator of the paper's Sec. II-III: E independent teams of n point-mass robots,
each in a wind field of a split, with the paper's sensors, state and reward, and the
classical compensation controllers.

Interface (what the training code relies on)::

    env = SwarmEnv(cfg: SwarmConfig, winds: WindBank, num_envs: int, seed: int)
    obs = env.reset()                                   # Observation
    obs, reward, done, info = env.step(compensation)    # compensation: (E, n, 2), N,
                                                        # clipped to +-env.force_bound
    obs.features   # (E, n, F) float32: s_i = e || v || p (F = 7; 9 with the previous f_c)
    obs.neighbors  # (E, n, k) long, nearest first, no self loops
    obs.rel_pos    # (E, n, k, 2) float32, r_j - r_i from measured positions, m
    obs.positions  # (E, n, 2) float32, measured, m
    reward         # (E, n) float32, -||beta (.) e||_1 per robot
    done           # bool: all environments run in lockstep for episode_steps steps;
                   # reset() starts new episodes, redrawing fields and placements
    env.obs_dim, env.n, env.k, env.num_envs, env.force_bound (N, per axis), env.cfg

Extras beyond that contract: ``SwarmEnv(..., first_env=i)`` runs environment ``i`` of a
larger batch alone; ``env.reset(fields=None, seed=None)`` can fix the field of each
environment and reseed; ``obs.tracking_error`` (r_d - r measured, m); ``info`` (a
:class:`~windswarm.swarm.env.StepInfo` mapping, each tensor made on first access) holds the
``tracking``, ``compensation`` and ``drag`` forces of the step (E, n, 2) in N and the true
``position_error`` (E, n) in m. Every random number comes from per-environment
``torch.Generator`` streams seeded from ``(seed, environment id)``. The simulation runs on
the host in NumPy and numba; the tensors it hands out are on the device of the WindBank.
``obs.neighbors``/``obs.rel_pos`` are built on first use.

.. autosummary::

   config        SwarmConfig, its validation and the noise presets
   dynamics      drag and the explicit-Euler substeps
   formation     lattices, placement and desired trajectories
   graph         the kNN graph
   sensors       noise streams and the pressure models
   env           SwarmEnv, Observation and StepInfo
   layout        the simulator's component-first arrays and the interface's layout
   controllers   tracking only, disturbance observer, integral (PID), oracle; the registry
   rollout       run an episode, record it as an xarray Dataset
   winds         the WindBank of a dataset split
   commands      ``windswarm rollout``
"""

import sys
import types

from windswarm.swarm.config import NOISE_PRESETS, SwarmConfig

# the simulator's names load on first use (torch, numba), so that `SwarmConfig` and
# `import windswarm.swarm.config` stay light (tests/test_imports.py)
_LAZY = {
    **dict.fromkeys(
        [
            "CONTROLLERS",
            "CompensationController",
            "DisturbanceObserver",
            "IntegralController",
            "Oracle",
            "TrackingOnly",
            "make_controller",
            "register_controller",
            "resolve_controller",
        ],
        "windswarm.swarm.controllers",
    ),
    **dict.fromkeys(["Observation", "StepInfo", "SwarmEnv"], "windswarm.swarm.env"),
    "knn": "windswarm.swarm.graph",
    "load_wind_split": "windswarm.swarm.winds",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Package(types.ModuleType):
    # The function rollout shares its name with its module, and importing the module sets
    # the package's attribute to the module: this property keeps it the function.
    @property
    def rollout(self):
        from windswarm.swarm.rollout import rollout

        return rollout

    @rollout.setter
    def rollout(self, module) -> None:
        pass


sys.modules[__name__].__class__ = _Package


__all__ = [
    # configuration
    "SwarmConfig",
    "NOISE_PRESETS",
    # environment
    "SwarmEnv",
    "Observation",
    "StepInfo",
    "knn",
    "load_wind_split",
    # controllers
    "CompensationController",
    "TrackingOnly",
    "DisturbanceObserver",
    "IntegralController",
    "Oracle",
    "make_controller",
    "register_controller",
    "resolve_controller",
    "CONTROLLERS",
    # records
    "rollout",
]
