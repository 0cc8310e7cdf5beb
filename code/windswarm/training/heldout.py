"""Held-out position error during training (:mod:`windswarm.training.heldout`)
============================================================================

For the training curves only: it is never used to select a checkpoint.
"""

from __future__ import annotations

import torch

from windswarm.agents.controller import LearnedController
from windswarm.agents.policy import Actor
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import SwarmEnv
from windswarm.wind.sampler import WindBank


@torch.no_grad()
def position_error(
    actor: Actor, model: str, swarm_cfg: SwarmConfig, winds: WindBank, num_envs: int, seed: int
) -> float:
    """Mean true position error ``||r_d - r||`` (m) of the deterministic policy ``tanh(mu)``.

    Over one episode of ``num_envs`` environments (the same ones for a given seed), all
    steps and robots. The actor is left in training mode.
    """
    env = SwarmEnv(swarm_cfg, winds, num_envs, seed)
    controller = LearnedController(actor, model)
    obs = env.reset()
    controller.reset(env)
    errors = []
    for _ in range(swarm_cfg.episode_steps):
        obs, _, _, info = env.step(controller(obs))
        errors.append(info["position_error"].mean())  # true ||r_d - r||, m
    actor.train()
    return float(torch.stack(errors).mean())
