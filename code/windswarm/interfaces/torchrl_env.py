"""A TorchRL environment over the swarm simulator (:mod:`windswarm.interfaces.torchrl_env`)
=========================================================================================

:class:`SwarmTorchRLEnv` is a ``torchrl.envs.EnvBase`` over
:class:`windswarm.swarm.SwarmEnv`: ``E`` teams of ``n`` robots with batch size ``[E]``,
the robots one agent group ``"robots"`` of shape ``[E, n]`` (TorchRL's multi-agent
convention, as in VMAS). Keys and specs (``F`` = 7, or 9 with
``state_prev_compensation``; ``k = min(cfg.k, n - 1)``):

===================================  ==============  =========================================
key                                  shape, dtype    what
===================================  ==============  =========================================
``("robots", "observation")``        [E, n, F] f32   the paper's state s_i = e || v~ || p~
                                                     (m, m/s; m/s; Pa) [|| previous f_c, N]
``("robots", "position")``           [E, n, 2] f32   measured position, m
``("robots", "tracking_error")``     [E, n, 2] f32   r_d - r~, m (for integral-type policies)
``("robots", "neighbors")``          [E, n, k] i64   kNN graph, nearest first (``graph=True``)
``("robots", "rel_pos")``            [E, n, k, 2]    r_j - r_i, m (``graph=True``)
``("robots", "info", ...)``          [E, n, *]       privileged, of the step just taken: true
                                                     ``position_error`` (m, [E, n, 1]),
                                                     ``tracking``, ``compensation``, ``drag``
                                                     forces (N, [E, n, 2]); zeros at reset
                                                     (``privileged=True``)
``"field_index"``                    [E] i64         field of each team in the wind bank
``("robots", "action")``             [E, n, 2] f32   compensation f_c, N, bounded per axis to
                                                     +- ``force_bound`` (the drag of a
                                                     ``force_bound_wind`` wind)
``("robots", "reward")``             [E, n, 1] f32   -|| beta (.) e ||_1 (``l2``: 2-norm), <= 0
``"done"``, ``"truncated"``          [E, 1] bool     True after ``episode_steps`` steps
``"terminated"``                     [E, 1] bool     always False: episodes end by time limit
===================================  ==============  =========================================

The teams run in lockstep, so all of them end together and a reset restarts all of them
(a partial ``_reset`` mask is refused). Every :class:`~windswarm.swarm.SwarmConfig`
setting is reachable: pass a config, or keyword overrides to :meth:`from_profile`.

.. autosummary::

   SwarmTorchRLEnv   the environment
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from windswarm.interfaces import require

require("torchrl")

import torch  # noqa: E402
from tensordict import TensorDict, TensorDictBase  # noqa: E402
from torchrl.data import Bounded, Categorical, Composite, Unbounded  # noqa: E402
from torchrl.envs import EnvBase  # noqa: E402

from windswarm.swarm.config import SwarmConfig  # noqa: E402
from windswarm.swarm.env import Observation, SwarmEnv  # noqa: E402
from windswarm.wind.sampler import WindBank  # noqa: E402

GROUP = "robots"
INFO_FORCES = ("tracking", "compensation", "drag")


class SwarmTorchRLEnv(EnvBase):
    """``E`` robot teams in wind fields as a batched TorchRL environment.

    Parameters
    ----------
    cfg : SwarmConfig
        Simulator, sensor, state and reward settings (every switch is honoured).
    winds : WindBank
        Fields to draw from (one split); the environment lives on its device.
    num_envs : int
        Number E of teams, the batch size.
    seed : int
        Root seed of the simulator's streams (see :class:`~windswarm.swarm.SwarmEnv`);
        ``set_seed(s)`` reseeds them at the next reset.
    graph : bool
        Expose the kNN graph (``neighbors``, ``rel_pos``); False skips building it.
    privileged : bool
        Expose the step's true forces and position error under ``("robots", "info")``.
    first_env : int
        Global id of team 0 (see :class:`~windswarm.swarm.SwarmEnv`).

    Attributes
    ----------
    swarm : SwarmEnv
        The wrapped simulator (for its privileged views: ``position``, ``drag``, ...).
    n, k, obs_dim : int
    force_bound : float
        Per-axis bound of the action, N.
    """

    batch_locked = True

    def __init__(
        self,
        cfg: SwarmConfig,
        winds: WindBank,
        num_envs: int = 1,
        seed: int = 0,
        *,
        graph: bool = True,
        privileged: bool = True,
        first_env: int = 0,
    ) -> None:
        self.swarm = SwarmEnv(cfg, winds, num_envs, seed, first_env=first_env)
        super().__init__(device=self.swarm.device, batch_size=torch.Size([num_envs]))
        self.cfg, self.graph, self.privileged = cfg, graph, privileged
        self.n, self.k, self.obs_dim = self.swarm.n, self.swarm.k, self.swarm.obs_dim
        self.force_bound = float(self.swarm.force_bound)
        self._next_seed: int | None = None
        self._fields: torch.Tensor | None = None
        self._last: TensorDictBase | None = None  # latest observation, for a no-op reset
        self._make_specs()

    @classmethod
    def from_profile(
        cls,
        profile: str | Path,
        split: str = "train",
        num_envs: int = 1,
        seed: int = 0,
        data_dir: str | Path | None = None,
        graph: bool = True,
        privileged: bool = True,
        **swarm: Any,
    ) -> SwarmTorchRLEnv:
        """The environment of a profile's ``swarm`` section and wind split.

        Parameters
        ----------
        profile : path
            Profile YAML (``config/default.yaml``), validated against its schema.
        split : {"train", "val", "test"}
            Wind split (:func:`windswarm.swarm.winds.load_wind_split`): ``train`` is the
            recorded train fields less the profile's ``train.val_fields`` validation fields.
        data_dir : path, optional
            Wind folder; default the profile's ``wind_dir``.
        **swarm
            Overrides of :class:`~windswarm.swarm.SwarmConfig` fields (``n=9``,
            ``drag_update="substep"``, ...); an unknown name raises a TypeError.
        """
        from windswarm.config import load_config, section
        from windswarm.swarm.winds import load_wind_split

        config = load_config(profile)
        cfg = dataclasses.replace(section(config, "swarm", SwarmConfig), **swarm)
        # "train" leaves out the validation fields, as `windswarm train` does
        val_fields, seed_root = int(config["train"]["val_fields"]), int(config["seed"])
        winds = load_wind_split(data_dir or config["wind_dir"], split, "cpu", val_fields, seed_root)
        return cls(cfg, winds, num_envs, seed, graph=graph, privileged=privileged)

    # ------------------------------------------------------------------ specs

    def _make_specs(self) -> None:
        E, n, k, F = self.batch_size[0], self.n, self.k, self.obs_dim
        dev, f32 = self.device, torch.float32
        robots = {
            "observation": Unbounded((E, n, F), dtype=f32, device=dev),
            "position": Unbounded((E, n, 2), dtype=f32, device=dev),
            "tracking_error": Unbounded((E, n, 2), dtype=f32, device=dev),
        }
        if self.graph:
            robots["neighbors"] = Bounded(
                0, max(n - 1, 0), (E, n, k), dtype=torch.int64, device=dev
            )
            robots["rel_pos"] = Unbounded((E, n, k, 2), dtype=f32, device=dev)
        if self.privileged:
            info = {"position_error": Unbounded((E, n, 1), dtype=f32, device=dev)}
            info.update({f: Unbounded((E, n, 2), dtype=f32, device=dev) for f in INFO_FORCES})
            robots["info"] = Composite(info, shape=(E, n), device=dev)
        num_fields = self.swarm.winds.num_fields
        self.observation_spec = Composite(
            {
                GROUP: Composite(robots, shape=(E, n), device=dev),
                "field_index": Bounded(0, num_fields - 1, (E,), dtype=torch.int64, device=dev),
            },
            shape=(E,),
            device=dev,
        )
        bound = self.force_bound
        self.action_spec = Composite(
            {
                GROUP: Composite(
                    action=Bounded(-bound, bound, (E, n, 2), dtype=f32, device=dev),
                    shape=(E, n),
                    device=dev,
                )
            },
            shape=(E,),
            device=dev,
        )
        self.reward_spec = Composite(
            {
                GROUP: Composite(
                    reward=Unbounded((E, n, 1), dtype=f32, device=dev), shape=(E, n), device=dev
                )
            },
            shape=(E,),
            device=dev,
        )
        flag = Categorical(2, (E, 1), dtype=torch.bool, device=dev)
        self.done_spec = Composite(
            done=flag.clone(), terminated=flag.clone(), truncated=flag.clone(), shape=(E,)
        )

    # ------------------------------------------------------------------ API

    def fix_fields(self, fields: torch.Tensor | None) -> None:
        """Run every following episode in ``fields`` (LongTensor (E,), indices into the
        bank), or in random fields again with None."""
        self._fields = None if fields is None else torch.as_tensor(fields, dtype=torch.long)

    def _set_seed(self, seed: int | None) -> None:
        # applied at the next reset, which reseeds every stream of the simulator
        self._next_seed = None if seed is None else int(seed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset")
            if not bool(mask.any()) and self._last is not None:
                return self._last.clone()  # nothing to reset
            if not bool(mask.all()):
                raise RuntimeError(
                    "SwarmTorchRLEnv runs its teams in lockstep and resets all of them "
                    f"together; got a partial _reset mask {mask.reshape(-1).tolist()}"
                )
        obs = self.swarm.reset(fields=self._fields, seed=self._next_seed)
        self._next_seed = None
        zeros = torch.zeros(*self.batch_size, self.n, 2, device=self.device)
        info = None
        if self.privileged:
            r_err = self.swarm.target_position - self.swarm.position
            info = {f: zeros for f in INFO_FORCES}
            info["position_error"] = r_err.norm(dim=-1, keepdim=True).float()
        done = torch.zeros(*self.batch_size, 1, dtype=torch.bool, device=self.device)
        out = self._observation_td(obs, info)
        out.update({"done": done, "terminated": done.clone(), "truncated": done.clone()})
        self._last = out
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get((GROUP, "action"))
        obs, reward, done, info = self.swarm.step(action)
        extra = None
        if self.privileged:
            extra = {f: info[f].float() for f in INFO_FORCES}
            extra["position_error"] = info["position_error"][..., None].float()
        out = self._observation_td(obs, extra)
        out.set((GROUP, "reward"), reward[..., None])
        truncated = torch.full((*self.batch_size, 1), done, dtype=torch.bool, device=self.device)
        out.update(
            {"done": truncated, "terminated": torch.zeros_like(truncated), "truncated": truncated}
        )
        self._last = out.exclude((GROUP, "reward"))
        return out

    def _observation_td(
        self, obs: Observation, info: Mapping[str, torch.Tensor] | None
    ) -> TensorDictBase:
        E, n = self.batch_size[0], self.n
        robots = {
            "observation": obs.features,
            "position": obs.positions,
            "tracking_error": obs.tracking_error,
        }
        if self.graph:
            robots["neighbors"] = obs.neighbors
            robots["rel_pos"] = obs.rel_pos
        if info is not None:
            robots["info"] = TensorDict(info, batch_size=(E, n), device=self.device)
        return TensorDict(
            {
                GROUP: TensorDict(robots, batch_size=(E, n), device=self.device),
                "field_index": self.swarm.field_index.clone(),
            },
            batch_size=self.batch_size,
            device=self.device,
        )
