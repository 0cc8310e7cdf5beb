"""Learned policies as compensation controllers (:mod:`windswarm.agents.controller`)
=================================================================================

.. autosummary::

   AgentIO            observation -> network input, unit action -> force (N), per model
   LearnedController  a trained actor behind the swarm's ``CompensationController`` interface

The networks work in the unit box ``[-1, 1]^2``; the simulator takes newtons. ``AgentIO``
does the conversion, ``f = a f_max`` per axis. (The paper scales ``tanh`` by
``sqrt(2) f_max``; the simulator clips each axis at ``f_max``, so that scale would only
add a band of actions that all clip to the same force.) For ``residual_dob`` it also runs
the disturbance observer: the network sees ``s_i || f_dob / f_max`` and its action is
added to ``f_dob``. The observer's memory of the last compensation is set to the force
actually applied (observer + residual, clipped), so its estimate stays that of the true
disturbance.

Call order per step: :meth:`AgentIO.inputs` on the observation, then
:meth:`AgentIO.compensation` on the action for that observation (both are stateful for
the residual model); :meth:`AgentIO.reset` after each ``env.reset()``.
"""

from __future__ import annotations

import torch
from torch import Tensor

from windswarm.agents.gcnn import make_graph
from windswarm.agents.policy import Actor
from windswarm.agents.registry import ModelSpec, get_spec
from windswarm.swarm.controllers import CompensationController, DisturbanceObserver
from windswarm.swarm.env import Observation, SwarmEnv


class AgentIO:
    """The interface between a model's networks and the simulator.

    Parameters
    ----------
    spec : ModelSpec or str
        The model (see :mod:`windswarm.agents.registry`).
    """

    def __init__(self, spec: ModelSpec | str) -> None:
        self.spec = get_spec(spec) if isinstance(spec, str) else spec
        self.observer: DisturbanceObserver | None = None
        self._base: Tensor | None = None  # f_dob of the current step, N

    def reset(self, env: SwarmEnv) -> None:
        """Start an episode in ``env``; checks the state has the width the model needs."""
        if env.cfg.state_prev_compensation != self.spec.prev_compensation:
            raise ValueError(
                f"model {self.spec.name!r} needs swarm.state_prev_compensation = "
                f"{self.spec.prev_compensation}, the environment has "
                f"{env.cfg.state_prev_compensation}"
            )
        self.bound = env.force_bound  # N, per axis
        if self.spec.residual == "dob":
            self.observer = DisturbanceObserver(env.cfg.observer_cutoff_hz)
            self.observer.reset(env)

    def inputs(self, obs: Observation) -> Tensor:
        """Node input of the networks, (E, n, F) (F + 2 for the residual model)."""
        if self.observer is None:
            return obs.features
        self._base = self.observer(obs)  # (E, n, 2) N
        return torch.cat([obs.features, self._base / self.bound], dim=-1)

    def compensation(self, action: Tensor) -> Tensor:
        """Force (E, n, 2) in N from a unit action (E, n, 2), within ±bound per axis."""
        force = action * self.bound
        if self.observer is not None:
            force = (self._base + force).clamp(-self.bound, self.bound)
            self.observer.previous = force  # what is applied, not the observer's own output
        return force


class LearnedController(CompensationController):
    """A trained actor as a compensation controller: ``reset(env)``, then ``controller(obs)``.

    Parameters
    ----------
    actor : Actor
        Trained actor (``windswarm.training.checkpoint.load_controller`` loads one).
    model : str
        Its model name (fixes inputs and residual).
    deterministic : bool
        ``tanh(mu)`` (evaluation, default) or a sample of the policy.
    generator : torch.Generator, optional
        Source of the samples when not deterministic.
    """

    learned = True

    def __init__(
        self,
        actor: Actor,
        model: str,
        deterministic: bool = True,
        generator: torch.Generator | None = None,
    ) -> None:
        self.actor, self.io = actor.eval(), AgentIO(model)
        self.name, self.label = model, self.io.spec.label
        self.state_prev_compensation = self.io.spec.prev_compensation
        self.deterministic, self.generator = deterministic, generator

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.io.reset(env)
        self.n = env.n

    @torch.no_grad()
    def __call__(self, obs: Observation) -> Tensor:
        x = self.io.inputs(obs)  # (E, n, F)
        graph = make_graph(obs.neighbors, self.n, rel_pos=obs.rel_pos)
        if self.deterministic:
            action = torch.tanh(self.actor(x, graph)[0])
        else:
            action = self.actor.get_action(x, graph, self.generator)[0]
        return self.io.compensation(action)
