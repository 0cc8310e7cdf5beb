"""Evaluate a controller with a profile's frozen protocol (:mod:`windswarm.evaluation.run`)
========================================================================================

The library entry point behind ``windswarm evaluate``: give it any
:class:`~windswarm.swarm.controllers.CompensationController` (a classical one, a trained
:class:`~windswarm.agents.controller.LearnedController`, or your own class) and a profile,
and it runs the profile's frozen protocol (:mod:`windswarm.evaluation.protocol`) on the
fields of ``evaluation.split`` exactly as the command does, so the result joins the
shipped methods' results (:func:`windswarm.evaluation.results.combine`)::

    from windswarm.evaluation.run import evaluate_controller
    ds = evaluate_controller(MyController(), "config/default.yaml")

.. autosummary::

   settings              the profile's evaluation and swarm sections, with n/k overrides
   load_protocol_winds   the fields of ``evaluation.split``, to share between evaluations
   evaluate_controller   profile + controller -> the protocol's record (xarray.Dataset)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import torch
import xarray as xr

from windswarm.config import load_config, section
from windswarm.evaluation import protocol
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import CompensationController
from windswarm.swarm.winds import load_wind_split
from windswarm.training import checkpoint as ckpt
from windswarm.wind.sampler import WindBank


def _profile(config: dict[str, Any] | str | Path) -> dict[str, Any]:
    return config if isinstance(config, dict) else load_config(config)


def settings(
    config: dict[str, Any] | str | Path, n: int | None = None, k: int | None = None
) -> tuple[protocol.EvalConfig, SwarmConfig]:
    """The profile's ``evaluation`` section (``n``, ``k`` overridden) and ``swarm`` section.

    Raises
    ------
    ConfigError, ValueError
        Naming the key at fault.
    """
    config = _profile(config)
    cfg = section(config, "evaluation", protocol.EvalConfig)
    overrides = {"n": n, "k": k}
    cfg = dataclasses.replace(cfg, **{key: v for key, v in overrides.items() if v is not None})
    return cfg, section(config, "swarm", SwarmConfig)


def _device(cfg: protocol.EvalConfig) -> str:
    return cfg.device if cfg.device == "cpu" or torch.cuda.is_available() else "cpu"


def load_protocol_winds(
    config: dict[str, Any] | str | Path,
    cfg: protocol.EvalConfig | None = None,
    data_dir: str | Path | None = None,
) -> WindBank:
    """The fields of ``evaluation.split`` on the protocol's device.

    Load them once and pass them as ``winds`` to several :func:`evaluate_controller` calls
    of one profile (e.g. every team size of a sensitivity sweep): the fields depend on the
    split, not on ``n`` or ``k``.
    """
    config = _profile(config)
    cfg = cfg or settings(config)[0]
    data_dir = Path(data_dir or config["wind_dir"])
    # the validation split is the training's (train.val_fields of the recorded train fields)
    val_fields = int(config.get("train", {}).get("val_fields", 0))
    return load_wind_split(
        data_dir, cfg.split, _device(cfg), val_fields, int(config.get("seed", 0))
    )


def evaluate_controller(
    controller: CompensationController,
    config: dict[str, Any] | str | Path,
    *,
    data_dir: str | Path | None = None,
    cfg: protocol.EvalConfig | None = None,
    swarm_cfg: SwarmConfig | None = None,
    method: str | None = None,
    train_seed: int = 0,
    attrs: dict[str, Any] | None = None,
    variables: tuple[str, ...] = tuple(protocol.RECORDED),
    winds: WindBank | None = None,
) -> xr.Dataset:
    """Run ``controller`` on the frozen protocol of the profile ``config``.

    Parameters
    ----------
    controller : CompensationController
        Declares ``name``, ``label`` and ``learned`` (class attributes).
    config : dict or path
        A profile (``config/default.yaml``) or its loaded form.
    data_dir : path, optional
        The wind dataset (default: the profile's ``wind_dir``, relative to the working
        directory).
    cfg, swarm_cfg : optional
        The protocol and simulator settings (default: :func:`settings`, then
        :func:`~windswarm.evaluation.protocol.protocol_swarm` with the controller's
        ``state_prev_compensation``).
    method : str, optional
        The ``method`` coordinate (default: ``controller.name``).
    train_seed : int
        The ``seed`` coordinate (0 for a classical controller).
    attrs : dict, optional
        Extra global attributes.
    variables : tuple of str
        Recorded variables to keep.
    winds : WindBank, optional
        The fields of ``evaluation.split`` from :func:`load_protocol_winds` (default: loaded
        here).

    Returns
    -------
    xarray.Dataset
        As :func:`windswarm.evaluation.protocol.evaluate`, with the profile, the sha256 of
        the wind index and the git commit in the attributes. Sets torch's intra-op threads
        to ``evaluation.num_threads`` (part of the protocol: fixes the arithmetic).
    """
    config = _profile(config)
    if cfg is None or swarm_cfg is None:
        cfg_default, profile_swarm = settings(config)
        cfg = cfg or cfg_default
        prev = bool(getattr(controller, "state_prev_compensation", False))
        swarm_cfg = swarm_cfg or protocol.protocol_swarm(profile_swarm, cfg, prev)
    device = _device(cfg)
    data_dir = Path(data_dir or config["wind_dir"])
    if cfg.num_threads > 0:
        torch.set_num_threads(cfg.num_threads)
    if winds is None:
        winds = load_protocol_winds(config, cfg, data_dir)
    if hasattr(controller, "actor"):
        controller.actor.to(device)
    attrs = {
        "profile": str(config.get("profile", "")),
        **(attrs or {}),
        "wind_index_sha256": ckpt.sha256_file(data_dir / "index.csv") or "",
        "git_commit": ckpt.git_commit(),
    }
    return protocol.evaluate(
        controller,
        swarm_cfg,
        winds,
        cfg,
        method or controller.name,
        train_seed,
        attrs,
        variables=variables,
    )
