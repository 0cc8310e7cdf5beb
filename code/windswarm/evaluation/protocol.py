"""The frozen evaluation protocol (:mod:`windswarm.evaluation.protocol`)
=====================================================================

Every method, learned or classical, is evaluated on the same episodes:

- the fields of the ``test`` split of ``index.csv`` (``EvalConfig.split``; ``val`` for
  the validation fields of :mod:`windswarm.swarm.winds`);
- ``episodes = S F`` episodes, ``S`` per field (the default profile: 3 in each of the 10
  test fields); episode ``i`` runs in field ``i mod F`` (in increasing id order), so field
  ``f`` holds episodes ``f, f + F, ..., f + (S - 1) F``. Each episode's formation placement
  (corner and heading: a distinct start in its field) and sensor noise come from the
  simulator's streams of environment ``i`` under the *episode seed* derived from
  ``EvalConfig.seed`` (:func:`episode_seed`), so every method and every checkpoint meets
  the same winds, starts and noise. The start of each episode is recorded
  (``start_x``, ``start_y``: the formation's centre);
- ``n = 25`` robots, ``k = 12`` neighbours, unless an experiment varies them; the rest of
  the simulator (sensors, gains, time step) is the profile's ``swarm`` section, which
  must be the one the checkpoint was trained with;
- deterministic policies (``tanh(mu)`` for the learned ones);
- episodes simulated ``batch_envs`` at a time on ``num_threads`` torch threads, so that
  the same evaluation of the same checkpoint gives bitwise the same numbers.

:func:`evaluate` returns, and :func:`write` stores, an :class:`xarray.Dataset` with the
per-step, per-robot variables of :data:`RECORDED` on dims
``(method, seed, episode, robot, time)`` (``seed`` is the training seed; a classical
controller has the single seed 0), ``reynolds`` on ``(episode, time)``, ``field_id``
and the start on ``episode``; the protocol is recorded in the attributes. Row
``time = t dt`` holds the state at ``t dt`` and the forces applied over ``[t dt, (t + 1) dt)``.

.. autosummary::

   EvalConfig       the ``evaluation`` section of a profile
   episode_seed     the seed of the evaluation episodes
   protocol_swarm   the simulator settings of the protocol
   evaluate         run a controller on the protocol's episodes
   write            atomic netCDF output
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import xarray as xr

from windswarm.agents.registry import MODELS
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import CONTROLLERS, CompensationController
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rollout import rollout
from windswarm.wind.sampler import WindBank

PROTOCOL = "windswarm-eval-1"
CLASSICAL = tuple(CONTROLLERS)  # the built-in classical controllers: tracking, observer, ...
CI_UNITS = ("field", "episode")
ESTIMATOR_CHOICES = ("mean", "iqm", "auto")
EVAL_STREAM = 0x6576616C  # "eval": keeps the evaluation episodes apart from training's

# name in the output: (units, long name); all on (method, seed, episode, robot, time)
RECORDED: dict[str, tuple[str, str]] = {
    "position_error": ("m", "distance to the target, ||r_d - r||"),
    "velocity_error": ("m s-1", "velocity error, ||v_d - v||"),
    "control_magnitude": ("N", "total control force magnitude, ||u_tt + f_c||"),
    "tracking_magnitude": ("N", "tracking component of the control, ||u_tt||"),
    "compensation_magnitude": ("N", "compensation component of the control, ||f_c||"),
    "drag_magnitude": ("N", "true drag force magnitude, ||f_drag||"),
}

# row labels of the shipped methods, declared by the model specs and controller classes;
# an evaluation file records its own method's label (attribute ``label``)
LABELS = {
    **{name: spec.label for name, spec in MODELS.items()},
    **{name: cls.label for name, cls in CONTROLLERS.items()},
}


@dataclass
class EvalConfig:
    """Settings of the frozen evaluation (the ``evaluation`` section of a profile)."""

    seed: int = 0
    """Root seed of the evaluation episodes (and of the bootstrap generator)."""
    device: str = "cpu"
    """Torch device of the simulation and the policies (cpu if cuda is absent)."""
    num_threads: int = 1
    """Torch intra-op threads during an evaluation, count (fixed for bitwise repeats)."""
    split: str = "test"
    """Wind split the episodes run in: test (frozen evaluation), val (design choices) or train."""
    episodes: int = 30
    """Evaluation episodes per method, count; a multiple of the split's F fields (i in i mod F)."""
    batch_envs: int = 20
    """Episodes simulated together, count (part of the protocol: fixes the arithmetic)."""
    n: int = 25
    """Robots per team unless an experiment varies it, count (a perfect square)."""
    k: int = 12
    """Neighbours per robot unless an experiment varies it, count."""
    episode_steps: int | None = None
    """Control steps per episode, count; None: the swarm section's (900 = 60 s)."""
    confidence: float = 0.95
    """Coverage of the confidence intervals, probability."""
    bootstrap_reps: int = 10000
    """Bootstrap replicates per interval, count."""
    estimator: str = "mean"
    """Point estimate of every table and figure: mean, iqm, or auto (iqm_min_seeds rule)."""
    iqm_min_seeds: int = 3
    """With estimator auto, the training seeds every learned method needs for the IQM, count."""
    ci_unit: str = "field"
    """Independent unit of the confidence intervals: field (episodes averaged per wind field)
    or episode."""
    table_times: tuple[float, ...] = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
    """Columns of the ablation table, s (the last step stands for the episode end)."""
    classical: tuple[str, ...] = ("tracking", "observer", "oracle")
    """Built-in classical controllers the workflow evaluates beside the learned models."""
    k_values: tuple[int, ...] = (2, 4, 8, 12, 16)
    """Neighbourhood sizes of the sensitivity experiment at n = evaluation.n, count."""
    n_values: tuple[int, ...] = (9, 16, 25, 36, 49, 64, 81, 100)
    """Formation sizes of the sensitivity experiment (train x test, k fixed), count."""

    def __post_init__(self) -> None:
        self.table_times = tuple(float(t) for t in self.table_times)
        self.classical = tuple(self.classical)
        self.k_values = tuple(int(k) for k in self.k_values)
        self.n_values = tuple(int(n) for n in self.n_values)
        if self.split not in ("train", "val", "test"):
            raise ValueError(f"evaluation.split = {self.split!r}: choose train, val or test")
        if self.estimator not in ESTIMATOR_CHOICES:
            raise ValueError(
                f"evaluation.estimator = {self.estimator!r}: choose {ESTIMATOR_CHOICES}"
            )
        if self.ci_unit not in CI_UNITS:
            raise ValueError(f"evaluation.ci_unit = {self.ci_unit!r}: choose {CI_UNITS}")
        for name in ("batch_envs", "k", "bootstrap_reps", "iqm_min_seeds"):
            if getattr(self, name) < 1:
                raise ValueError(f"evaluation.{name} = {getattr(self, name)}: must be >= 1")
        if self.episodes < 2:
            raise ValueError(f"evaluation.episodes = {self.episodes}: a CI needs >= 2 episodes")
        if self.episode_steps is not None and self.episode_steps < 1:
            raise ValueError(f"evaluation.episode_steps = {self.episode_steps}: must be >= 1")
        if not 0 < self.confidence < 1:
            raise ValueError(f"evaluation.confidence = {self.confidence}: must be in (0, 1)")
        for n in (self.n, *self.n_values):
            if n < 1 or math.isqrt(n) ** 2 != n:
                raise ValueError(f"evaluation: n = {n} is not a perfect square")
        unknown = set(self.classical) - set(CLASSICAL)
        if unknown:
            raise ValueError(f"evaluation.classical: unknown {sorted(unknown)}; see {CLASSICAL}")
        if not self.table_times or min(self.table_times) < 0:
            raise ValueError("evaluation.table_times: need times >= 0 s")


def episode_seed(seed: int) -> int:
    """Seed of the evaluation episodes (simulator streams), derived from the root ``seed``."""
    return int(np.random.SeedSequence([seed, EVAL_STREAM]).generate_state(1, np.uint32)[0])


def protocol_swarm(
    swarm_cfg: SwarmConfig, cfg: EvalConfig, prev_compensation: bool = False
) -> SwarmConfig:
    """The simulator settings of the protocol: the profile's, with ``n``, ``k`` and length.

    Parameters
    ----------
    swarm_cfg : SwarmConfig
        The profile's ``swarm`` section (what the checkpoints were trained with).
    cfg : EvalConfig
    prev_compensation : bool
        The state switch the evaluated model needs (``ModelSpec.prev_compensation``).
    """
    return replace(
        swarm_cfg,
        n=cfg.n,
        k=cfg.k,
        episode_steps=cfg.episode_steps or swarm_cfg.episode_steps,
        state_prev_compensation=prev_compensation,
    )


START_VARIABLES = (
    ("start_x", "m", "x of the formation's centre at t = 0"),
    ("start_y", "m", "y of the formation's centre at t = 0"),
)


def _starts(env: SwarmEnv) -> np.ndarray:
    """Centre of each environment's formation at its start, m, shape (E, 2)."""
    return env.targets.start.detach().cpu().double().mean(dim=1).numpy()


def _norm(da: xr.DataArray) -> xr.DataArray:
    return np.sqrt((da**2).sum("axis"))


@torch.no_grad()
def evaluate(
    controller: CompensationController,
    swarm_cfg: SwarmConfig,
    winds: WindBank,
    cfg: EvalConfig,
    method: str,
    train_seed: int = 0,
    attrs: dict[str, Any] | None = None,
    variables: tuple[str, ...] = tuple(RECORDED),
) -> xr.Dataset:
    """Run ``controller`` on the protocol's episodes and record them.

    Parameters
    ----------
    controller : CompensationController
        Classical, or a :class:`~windswarm.agents.controller.LearnedController`
        (deterministic); reset at the start of every batch of episodes.
    swarm_cfg : SwarmConfig
        Simulator settings, normally from :func:`protocol_swarm`.
    winds : WindBank
        The fields of ``cfg.split`` in increasing id order
        (:func:`windswarm.swarm.load_wind_split`).
    cfg : EvalConfig
    method : str
        Value of the ``method`` coordinate.
    train_seed : int
        Value of the ``seed`` coordinate (0 for a classical controller).
    attrs : dict, optional
        Extra global attributes (checkpoint, its sha256, ...).
    variables : tuple of str
        Which of :data:`RECORDED` to keep (all by default; the sensitivity experiments
        need only ``position_error``, a sixth of the size).

    Returns
    -------
    xarray.Dataset
        ``variables`` on ``(method, seed, episode, robot, time)``, ``reynolds``
        (dimensionless) on ``(episode, time)``, ``field_id`` on ``episode``.
    """
    _check_request(variables, cfg, winds)
    seed = episode_seed(cfg.seed)
    rec, starts = _run_episodes(controller, swarm_cfg, winds, cfg, seed)
    ds = xr.Dataset(_data_vars(rec, starts, variables, method, train_seed))
    ds = ds.drop_vars("axis", errors="ignore")
    ds["time"].attrs = {"units": "s", "long_name": "episode time"}
    ds["seed"].attrs = {"long_name": "training seed of the checkpoint (0: classical)"}
    ds.attrs = {
        "title": f"windswarm frozen evaluation of {method}",
        "protocol": PROTOCOL,
        "method": method,
        "name": method,
        "learned": int(bool(controller.learned)),  # declared by the controller's class
        "label": controller.display_label if method == controller.name else method,
        "train_seed": int(train_seed),
        "n": swarm_cfg.n,
        "k": min(swarm_cfg.k, swarm_cfg.n - 1),
        "split": cfg.split,
        "episodes": cfg.episodes,
        "episode_steps": swarm_cfg.episode_steps,
        "dt": swarm_cfg.dt,
        "episode_seed": seed,
        "field_ids": json.dumps([int(i) for i in winds.ids]),
        "eval_config": json.dumps(asdict(cfg), sort_keys=True),
        "swarm_config": json.dumps(asdict(swarm_cfg), sort_keys=True),
        "force_bound_N": float(rec.attrs["force_bound_N"]),
        **(attrs or {}),
    }
    return ds


def _check_request(variables: tuple[str, ...], cfg: EvalConfig, winds: WindBank) -> None:
    unknown = set(variables) - set(RECORDED)
    if unknown:
        raise ValueError(f"unknown variable(s) {sorted(unknown)}; recorded: {list(RECORDED)}")
    if cfg.episodes % winds.num_fields:
        raise ValueError(
            f"evaluation.episodes = {cfg.episodes}: must be a multiple of the "
            f"{winds.num_fields} fields of split {cfg.split!r}, so that every field holds "
            "equally many episodes"
        )


def _run_episodes(
    controller: CompensationController,
    swarm_cfg: SwarmConfig,
    winds: WindBank,
    cfg: EvalConfig,
    seed: int,
) -> tuple[xr.Dataset, np.ndarray]:
    """The rollouts of every episode, ``batch_envs`` at a time, and their starts (m)."""
    parts, starts = [], []
    for start in range(0, cfg.episodes, cfg.batch_envs):
        size = min(cfg.batch_envs, cfg.episodes - start)
        env = SwarmEnv(swarm_cfg, winds, size, seed, first_env=start)
        fields = torch.arange(start, start + size) % winds.num_fields
        part = rollout(env, controller, fields=fields)
        starts.append(_starts(env))
        parts.append(part.assign_coords(episode=np.arange(start, start + size)))
    rec = xr.concat(parts, dim="episode") if len(parts) > 1 else parts[0]
    return rec, np.concatenate(starts)  # (episodes, 2) m


def _data_vars(
    rec: xr.Dataset,
    start: np.ndarray,
    variables: tuple[str, ...],
    method: str,
    train_seed: int,
) -> dict[str, xr.DataArray]:
    """The recorded ``variables`` (float32, CF attributes), reynolds, field ids, starts."""
    values = {
        "position_error": rec["position_error"],
        "velocity_error": rec["velocity_error"],
        "control_magnitude": rec["control_magnitude"],
        "tracking_magnitude": rec["tracking_magnitude"],
        "compensation_magnitude": _norm(rec["compensation"]),
        "drag_magnitude": _norm(rec["drag"]),
    }
    data_vars: dict[str, Any] = {}
    for name in variables:
        units, long_name = RECORDED[name]
        da = values[name].astype(np.float32).expand_dims(method=[method], seed=[train_seed])
        data_vars[name] = da.transpose("method", "seed", "episode", "robot", "time").assign_attrs(
            units=units, long_name=long_name
        )
    data_vars["reynolds"] = rec["reynolds"].assign_attrs(
        units="1", long_name="Reynolds number of the flow, rho mean|w| L / mu"
    )
    data_vars["field_id"] = rec["field_id"]
    for j, (name, units, long_name) in enumerate(START_VARIABLES):
        data_vars[name] = xr.DataArray(start[:, j], dims="episode").assign_attrs(
            units=units, long_name=long_name
        )
    return data_vars


def write(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to netCDF-4 (zlib-compressed float32), atomically.

    The file appears only when complete, so a killed evaluation leaves no partial
    result for a workflow to take as done.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    encoding = {name: {"zlib": True, "complevel": 4} for name in RECORDED if name in ds}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # created with the umask's mode
    try:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
