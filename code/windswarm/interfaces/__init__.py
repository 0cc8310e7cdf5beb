"""Standard RL interfaces over the swarm simulator (:mod:`windswarm.interfaces`)
=============================================================================

Two adapters let RL libraries drive :class:`windswarm.swarm.SwarmEnv` without glue:

.. autosummary::

   torchrl_env.SwarmTorchRLEnv      TorchRL EnvBase: batch [E], agent group "robots" [E, n]
   pettingzoo_env.SwarmParallelEnv  PettingZoo ParallelEnv of one team: robot_0 ... robot_{n-1}

Neither library is needed by the rest of windswarm: the adapters import them on first
use, and name the pip command when they are missing::

    pip install torchrl==0.15.0 tensordict==0.15.7 pettingzoo==1.28.0
"""

from __future__ import annotations

import importlib
from typing import Any

PIP = "pip install torchrl==0.15.0 tensordict==0.15.7 pettingzoo==1.28.0"

# public name -> (module, library it needs)
_EXPORTS = {
    "SwarmTorchRLEnv": ("windswarm.interfaces.torchrl_env", "torchrl"),
    "SwarmParallelEnv": ("windswarm.interfaces.pettingzoo_env", "pettingzoo"),
}

__all__ = ["PIP", *_EXPORTS]


def require(library: str) -> None:
    """Raise an ImportError naming the pip command if ``library`` is not installed."""
    try:
        importlib.import_module(library)
    except ImportError as exc:
        raise ImportError(
            f"windswarm.interfaces needs the optional package {library!r}: {PIP}"
        ) from exc


def __getattr__(name: str) -> Any:
    # lazy: `import windswarm.interfaces` works without torchrl or pettingzoo
    if name not in _EXPORTS:
        raise AttributeError(f"module 'windswarm.interfaces' has no attribute {name!r}")
    module, library = _EXPORTS[name]
    require(library)
    return getattr(importlib.import_module(module), name)
