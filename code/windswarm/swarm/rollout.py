"""Episode records (:mod:`windswarm.swarm.rollout`)
===============================================

:func:`rollout` runs one episode in each environment of a :class:`SwarmEnv` with a
compensation controller and returns an :class:`xarray.Dataset` with dims
``(episode, robot, time[, axis])``. Row ``time = t dt`` holds the true state at that time
and the forces applied over ``[t dt, (t + 1) dt)``, for ``t = 0 .. episode_steps - 1``
(the authors' tables read steps 0, 150, ..., 899).

The Reynolds number is that of the flow, not of the robots: ``Re(t) = rho <|w|> L / mu``
with ``<|w|>`` the mean wind speed over a uniform 16 x 16 grid of the domain at time t,
``L`` the domain length and ``mu = 1.81e-5`` Pa s (as the authors defined it; they
averaged over random points of the workspace).
"""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import torch
import xarray as xr

from windswarm.swarm.controllers import CompensationController
from windswarm.swarm.env import SwarmEnv

AIR_VISCOSITY = 1.81e-5  # dynamic viscosity mu of air, Pa s
RE_GRID = 16  # points per side of the grid that averages the wind speed for Re

VARIABLES = {  # name: (dims after (episode, robot, time), units, long name)
    "position_error": ((), "m", "distance to the target, ||r_d - r||"),
    "velocity_error": ((), "m s-1", "velocity error, ||v_d - v||"),
    "control_magnitude": ((), "N", "total control force magnitude, ||u_tt + f_c||"),
    "tracking_magnitude": ((), "N", "tracking force magnitude, ||u_tt||"),
    "compensation": (("axis",), "N", "compensation force f_c"),
    "drag": (("axis",), "N", "true drag force of the relative wind"),
    "position": (("axis",), "m", "true robot position r"),
    "target_position": (("axis",), "m", "desired position r_d"),
    "reward": ((), "1", "reward of the step, -||beta (.) e||"),
}


def _norm(x: torch.Tensor) -> torch.Tensor:
    return torch.linalg.vector_norm(x, dim=-1)


@torch.no_grad()
def rollout(
    env: SwarmEnv, controller: CompensationController, fields: torch.Tensor | None = None
) -> xr.Dataset:
    """Run one episode in every environment of ``env`` and record it.

    Parameters
    ----------
    env : SwarmEnv
        The environments; each runs one episode (``env.num_envs`` episodes in all).
    controller : CompensationController
        Gives the compensation force at every step.
    fields : LongTensor, shape (E,), optional
        Field of each environment (see :meth:`SwarmEnv.reset`); drawn at random if None.

    Returns
    -------
    xarray.Dataset
        The variables of ``VARIABLES`` on ``(episode, robot, time[, axis])``, ``reynolds``
        on ``(episode, time)`` and ``field_id`` on ``episode``; CF ``units`` attributes.
    """
    cfg, steps = env.cfg, env.cfg.episode_steps
    obs = env.reset(fields)
    controller.reset(env)
    winds = env.winds
    axis = torch.linspace(0, 1, RE_GRID + 1, dtype=torch.float64)[:-1]
    gy, gx = torch.meshgrid(axis * winds.ly, axis * winds.lx, indexing="ij")
    grid = torch.stack([gx.reshape(-1), gy.reshape(-1)], -1).expand(env.num_envs, -1, -1)
    grid = grid.to(winds.device)

    rec: dict[str, list[torch.Tensor]] = {name: [] for name in [*VARIABLES, "reynolds"]}
    for _ in range(steps):
        rec["position_error"].append(_norm(env.target_position - env.position))
        rec["velocity_error"].append(_norm(env.target_velocity - env.velocity))
        rec["position"].append(env.position)
        rec["target_position"].append(env.target_position)
        speed = _norm(winds.sample(env.field_index, env.time, grid)[..., :2]).mean(-1)
        rec["reynolds"].append(cfg.air_density * speed * winds.lx / AIR_VISCOSITY)

        obs, reward, _, info = env.step(controller(obs))
        rec["control_magnitude"].append(_norm(info["tracking"] + info["compensation"]))
        rec["tracking_magnitude"].append(_norm(info["tracking"]))
        rec["compensation"].append(info["compensation"])
        rec["drag"].append(info["drag"])
        rec["reward"].append(reward)

    data_vars = {}
    for name, (extra, units, long_name) in VARIABLES.items():
        values = torch.stack(rec[name], dim=2).float().cpu().numpy()  # (E, n, T, ...)
        attrs = {"units": units, "long_name": long_name}
        data_vars[name] = (("episode", "robot", "time", *extra), values, attrs)
    re = torch.stack(rec["reynolds"], dim=1).cpu().numpy()
    attrs = {"units": "1", "long_name": "Reynolds number of the flow"}
    data_vars["reynolds"] = (("episode", "time"), re, attrs)
    ids = np.asarray(winds.ids)[env.field_index.cpu().numpy()]
    data_vars["field_id"] = (("episode",), ids, {"long_name": "wind field id in the dataset"})
    coords = {
        "episode": np.arange(env.num_envs),
        "robot": np.arange(env.n),
        "time": ("time", np.arange(steps) * cfg.dt, {"units": "s", "long_name": "episode time"}),
        "axis": ["x", "y"],
    }
    attrs = {
        "controller": controller.name,
        "swarm_config": json.dumps(asdict(cfg)),
        "force_bound_N": env.force_bound,
    }
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)
