"""A PettingZoo environment of one robot team (:mod:`windswarm.interfaces.pettingzoo_env`)
========================================================================================

:class:`SwarmParallelEnv` is a ``pettingzoo.ParallelEnv`` over a single-team
:class:`windswarm.swarm.SwarmEnv`: agents ``robot_0 ... robot_{n-1}`` act at once.

- observation of each robot: ``Box(F,)`` float32, the paper's state s_i = e || v~ || p~
  (``F`` = 7, 9 with ``state_prev_compensation``); with ``graph=True`` a ``Dict`` of that
  (``"observation"``), the measured ``"position"`` (m, ``Box(2,)``), the kNN
  ``"neighbors"`` (``Box(k,)`` int64 robot indices, nearest first) and ``"rel_pos"``
  (``Box(k, 2)``, r_j - r_i in m);
- action: ``Box(-force_bound, force_bound, (2,))`` float32, the compensation force in N;
- reward: ``-|| beta (.) e_i ||_1`` (the profile's ``reward_norm``), per robot;
- the episode ends by its time limit: after ``episode_steps`` steps every robot is
  *truncated* (never terminated) and ``agents`` becomes empty until the next reset;
- infos: the true ``position_error`` (m) of the robot after the step.

``state()`` is the whole team's features, flattened, ``(n F,)``.

.. autosummary::

   SwarmParallelEnv   the environment
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from windswarm.interfaces import require

require("pettingzoo")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from gymnasium import spaces  # noqa: E402
from pettingzoo import ParallelEnv  # noqa: E402

from windswarm.swarm.config import SwarmConfig  # noqa: E402
from windswarm.swarm.env import Observation, SwarmEnv  # noqa: E402
from windswarm.wind.sampler import WindBank  # noqa: E402


class SwarmParallelEnv(ParallelEnv):
    """One robot team in a wind field, as a PettingZoo parallel environment.

    Parameters
    ----------
    cfg : SwarmConfig
        Simulator, sensor, state and reward settings (every switch is honoured).
    winds : WindBank
        Fields to draw from (one split).
    seed : int
        Root seed of the simulator's streams; ``reset(seed=s)`` reseeds them.
    graph : bool
        Dict observations with the kNN graph instead of the bare feature vector.
    """

    metadata = {"name": "windswarm_swarm_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(
        self, cfg: SwarmConfig, winds: WindBank, seed: int = 0, *, graph: bool = False
    ) -> None:
        self.swarm = SwarmEnv(cfg, winds, 1, seed)
        self.cfg, self.graph, self.render_mode = cfg, graph, None
        n, k, F = self.swarm.n, self.swarm.k, self.swarm.obs_dim
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self.force_bound = float(self.swarm.force_bound)
        features = spaces.Box(-np.inf, np.inf, (F,), np.float32)
        if graph:
            obs_space: spaces.Space = spaces.Dict(
                {
                    "observation": features,
                    "position": spaces.Box(-np.inf, np.inf, (2,), np.float32),
                    "neighbors": spaces.Box(0, max(n - 1, 0), (k,), np.int64),
                    "rel_pos": spaces.Box(-np.inf, np.inf, (k, 2), np.float32),
                }
            )
        else:
            obs_space = features
        act_space = spaces.Box(-self.force_bound, self.force_bound, (2,), np.float32)
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: act_space for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, (n * F,), np.float32)
        self._features: np.ndarray | None = None

    @classmethod
    def from_profile(
        cls,
        profile: str | Path,
        split: str = "train",
        seed: int = 0,
        data_dir: str | Path | None = None,
        graph: bool = False,
        **swarm: Any,
    ) -> SwarmParallelEnv:
        """The environment of a profile's ``swarm`` section and wind split; ``**swarm``
        overrides :class:`~windswarm.swarm.SwarmConfig` fields."""
        from windswarm.config import load_config, section
        from windswarm.swarm.winds import load_wind_split

        config = load_config(profile)
        cfg = dataclasses.replace(section(config, "swarm", SwarmConfig), **swarm)
        # "train" leaves out the validation fields, as `windswarm train` does
        val_fields, seed_root = int(config["train"]["val_fields"]), int(config["seed"])
        winds = load_wind_split(data_dir or config["wind_dir"], split, "cpu", val_fields, seed_root)
        return cls(cfg, winds, seed, graph=graph)

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Reseed the simulator's streams first (same seed, same episode).
        options : dict, optional
            ``{"field": i}`` runs the episode in field ``i`` of the bank; other keys are
            ignored (PettingZoo's API test passes arbitrary options).
        """
        field = (options or {}).get("field")
        fields = None if field is None else torch.tensor([int(field)])
        obs = self.swarm.reset(fields=fields, seed=seed)
        self.agents = list(self.possible_agents)
        return self._observations(obs), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply every live robot's compensation force (N, shape (2,)) for one step.

        Returns the five dicts ``observations, rewards, terminations, truncations, infos``.
        """
        if not self.agents:
            raise RuntimeError("step() called before reset() or after the episode ended")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise KeyError(f"no action for {missing}: every live robot acts at every step")
        force = np.stack([np.asarray(actions[a], dtype=np.float64) for a in self.agents])
        if force.shape != (self.swarm.n, 2):
            raise ValueError(f"each action must have shape (2,), got {force.shape[1:]}")
        obs, reward, done, info = self.swarm.step(torch.from_numpy(force)[None])
        observations = self._observations(obs)
        r = reward[0].cpu().numpy()
        err = info["position_error"][0].cpu().numpy()
        agents = self.agents
        rewards = {a: float(r[i]) for i, a in enumerate(agents)}
        terminations = {a: False for a in agents}
        truncations = {a: bool(done) for a in agents}
        infos = {a: {"position_error": float(err[i])} for i, a in enumerate(agents)}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The team's features, (n F,) float32."""
        if self._features is None:
            raise RuntimeError("state() called before reset()")
        return self._features.reshape(-1)

    def render(self) -> None:
        return None

    def close(self) -> None:
        return None

    def _observations(self, obs: Observation) -> dict[str, Any]:
        features = obs.features[0].cpu().numpy()
        self._features = features
        if not self.graph:
            return {a: features[i] for i, a in enumerate(self.possible_agents)}
        positions = obs.positions[0].cpu().numpy()
        neighbors = obs.neighbors[0].cpu().numpy()
        rel_pos = obs.rel_pos[0].cpu().numpy()
        return {
            a: {
                "observation": features[i],
                "position": positions[i],
                "neighbors": neighbors[i],
                "rel_pos": rel_pos[i],
            }
            for i, a in enumerate(self.possible_agents)
        }
