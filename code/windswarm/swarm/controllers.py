"""Compensation controllers and their registry (:mod:`windswarm.swarm.controllers`)
================================================================================

A compensation controller maps an :class:`~windswarm.swarm.env.Observation` (features
and kNN graph) to a force ``f_c`` of shape (E, n, 2) in newtons, within ``±force_bound``
per axis; the robot applies ``u = u_tt + f_c``. Learned policies implement the same two
methods. The classical controllers here are per robot and ignore the graph; the
estimators of :mod:`windswarm.swarm.estimators` (residual feedback, decoded tracking, the
extrapolating, low-pass and neighbour-fused observers) register beside them.

A controller is named in a profile (``swarm.controller``) and on the command line
(``windswarm rollout --controller``, ``windswarm evaluate --method``) either by a
registered name (the built-ins below, registered with :func:`register_controller`) or by
an import path ``package.module:Class`` (or ``path/to/file.py:Class``) of any
:class:`CompensationController` subclass. The class declares what it is: ``name`` (the
method name in the results; default the class name), ``label`` (its row in tables) and
``learned`` (True for a trained policy; counted with the learned methods in the
statistics).

.. autosummary::

   CompensationController   the interface: reset(env), __call__(obs); name, label, learned
   TrackingOnly             f_c = 0 (the paper's baseline)
   DisturbanceObserver      one-step disturbance observer, optional low-pass (= INDI)
   IntegralController       integral action on the tracking error (PD + this = PID)
   Oracle                   cancels the true drag within the bound (privileged)
   register_controller      class decorator: make a controller selectable by its name
   resolve_controller       a registered name or ``module:Class`` -> the class
   import_object            ``module:attr`` -> the object (controller factories)
   make_controller          the controller named by ``SwarmConfig.controller``
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from pathlib import Path

# the estimators subclass the classical built-ins of _base and register on import, after
# them (estimators imports _base first): the registry's order is BUILTIN_CONTROLLERS'
from windswarm.swarm import estimators as _estimators  # noqa: F401
from windswarm.swarm._base import (
    CONTROLLERS,
    NAME,
    CompensationController,
    DisturbanceObserver,
    IntegralController,
    Oracle,
    TrackingOnly,
    register_controller,
)
from windswarm.swarm.config import (
    BUILTIN_CONTROLLERS,
    IMPORT_PATH,
    SwarmConfig,
    check_controller_spec,
)

# defined in _base (which estimators imports without this module: no import cycle)
__all__ = [
    "CONTROLLERS",
    "NAME",
    "CompensationController",
    "DisturbanceObserver",
    "IntegralController",
    "Oracle",
    "TrackingOnly",
    "import_object",
    "make_controller",
    "register_controller",
    "resolve_controller",
]


def _import_module(module: str, spec: str, key: str):
    if module.endswith(".py"):
        path = Path(module)
        if not path.is_file():
            raise ValueError(f"{key} = {spec!r}: file {path} not found")
        name = f"windswarm_plugin_{path.stem}"
        loader = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(loader)
        sys.modules[name] = mod
        loader.loader.exec_module(mod)
        return mod
    if os.getcwd() not in sys.path:  # as ``python -m``: modules of the working directory
        sys.path.append(os.getcwd())
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ValueError(f"{key} = {spec!r}: cannot import module {module!r} ({exc})") from exc


def import_object(spec: str, key: str = "swarm.controller") -> object:
    """The object named by an import path ``package.module:attr`` or ``file.py:attr``.

    A module is looked up on ``sys.path`` and then in the working directory (as
    ``python -m`` would); a ``.py`` path is loaded from that file.
    """
    match = IMPORT_PATH.match(spec) if isinstance(spec, str) else None
    if match is None:
        raise ValueError(f"{key} = {spec!r}: not an import path package.module:attr")
    mod = _import_module(match["module"], spec, key)
    if not hasattr(mod, match["attr"]):
        raise ValueError(f"{key} = {spec!r}: {match['module']} has no attribute {match['attr']!r}")
    return getattr(mod, match["attr"])


def resolve_controller(spec: str, key: str = "swarm.controller") -> type[CompensationController]:
    """The controller class named by ``spec``: a registered name or ``module:Class``.

    Parameters
    ----------
    spec : str
        ``"observer"``, ``"mypackage.controllers:MyController"`` or
        ``"path/to/file.py:MyController"``.
    key : str
        Where ``spec`` came from, for the error message.

    Raises
    ------
    ValueError
        Naming ``spec`` and what is wrong (unknown name, module not importable, no such
        attribute, not a :class:`CompensationController` subclass).
    """
    if spec in CONTROLLERS:  # the built-ins and names registered in this process
        return CONTROLLERS[spec]
    check_controller_spec(spec, key)  # the form module:Class, else "unknown" (names listed)
    if spec in BUILTIN_CONTROLLERS:  # named in swarm/config.py but registered by no class
        raise ValueError(f"{key} = {spec!r}: a built-in name no controller class registers")
    cls = import_object(spec, key)
    if not (isinstance(cls, type) and issubclass(cls, CompensationController)):
        raise ValueError(f"{key} = {spec!r}: {cls!r} is not a CompensationController subclass")
    return cls


def make_controller(cfg: SwarmConfig, spec: str | None = None) -> CompensationController:
    """The controller named by ``spec`` (default ``cfg.controller``), built from ``cfg``.

    Parameters
    ----------
    cfg : SwarmConfig
        Simulator settings; the controller's own settings (observer cut-off, integral
        gain) come from it through the class's :meth:`~CompensationController.from_config`.
    spec : str, optional
        A registered name or ``module:Class`` (see :func:`resolve_controller`).
    """
    return resolve_controller(spec or cfg.controller).from_config(cfg)
