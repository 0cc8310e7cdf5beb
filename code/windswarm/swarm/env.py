"""The batched swarm environment (:mod:`windswarm.swarm.env`)
==========================================================

``E`` independent environments of ``n`` robots each, stepped in lockstep. One control
step of length ``dt``:

1. the robot holds ``u = u_tt + f_c`` over the step: the tracking force computed from
   the measured state at the step's start plus the compensation, clipped per axis to
   ``force_bound``;
2. the dynamics advance ``substeps`` explicit-Euler substeps (:mod:`.dynamics`); the
   drag is that of the wind sampled at the robot's position and the step's start time,
   held over the step (``drag_update="step"``), or re-sampled every substep;
3. the wind and pressure are sampled at the new positions and time, the sensors add
   noise, and the state and reward follow the paper's equations:

   x_sim[t] = A x~[t-1] + B u_tt[t-1],  e = x_sim[t] - x~[t],  s_i = e || v~ || p~,
   r_i = -|| beta (.) e_i ||_1,

   where ``x~`` is the measured state, ``A = [[1, dt], [0, 1]]`` and ``B = [[0], [dt/m]]``
   (per axis). The tracking force is in newtons, ``u_tt = m (Kp (r_d - r~) + Kd (v_d - v~)
   + a_d)`` with the gains in acceleration units, so that ``B u_tt`` is a velocity.

Noise-free, with the drag held, this gives exactly

   e_r = -(c_N dt^2 / m) (u_tt + f_c + f_drag),    e_v = -(dt / m) (f_c + f_drag),

with ``c_N = (N - 1) / (2 N)`` (``prediction="substep"`` drops the ``u_tt`` term by
predicting with the same substeps). With the drag re-sampled at substeps ``j = 0..N-1``
(``h = dt / N``): ``e_v = -(h / m) (N f_c + sum_j f_j)`` and
``e_r = -(h^2 / m) (N (N - 1) / 2 (u_tt + f_c) + sum_j (N - 1 - j) f_j)``.

The simulator state is float64 and lives on the host in NumPy arrays stored component
first, (2, E, n) for a vector: every operation then runs as one contiguous loop, where
torch's dispatch and a (E, n, 2) layout cost several times the arithmetic at these sizes.
The wind sampler and the kNN graph are compiled with numba. Each operation rounds as the
torch operation it replaced, so the numbers are those of the earlier torch simulator, bit
for bit. The tensors the environment hands out (observations, rewards, forces and the
privileged state) are (E, n, ...) and on the WindBank's device; observations and rewards
are float32.

.. autosummary::

   SwarmEnv      the environment
   Observation   what the robots see: features, measured positions and the kNN graph
   StepInfo      the forces and the true position error of a step, made on first access
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import torch

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.dynamics import (
    drag_force,
    euler_held,
    euler_substep,
    held_position_factor,
    magnitude,
    sqrt,
)
from windswarm.swarm.formation import Targets, lattice
from windswarm.swarm.graph import RunningKnn, knn
from windswarm.swarm.layout import components_first, components_last
from windswarm.swarm.sensors import NoiseStream, pressure
from windswarm.wind.sampler import VARIABLES, WindBank

EPISODE_STREAM, NOISE_STREAM = 0, 1  # independent random streams of each environment


@dataclass
class Observation:
    """What the robots see after a reset or a step.

    Attributes
    ----------
    features : Tensor, shape (E, n, F), float32
        ``s_i = e || v~ || p~`` (F = 7): e = (e_x, e_y) in m and (e_vx, e_vy) in m/s,
        the measured velocity (m/s) and pressure (Pa); with ``state_prev_compensation``
        the previous compensation force (N) is appended (F = 9).
    positions : Tensor, shape (E, n, 2), float32
        Measured positions, m.
    tracking_error : Tensor, shape (E, n, 2), float32
        ``r_d - r~``, m: what the tracking controller sees; not part of ``s_i``.
    k : int
        Neighbours per robot.
    graph_builder : RunningKnn, optional
        The environment's :class:`~windswarm.swarm.graph.RunningKnn` (the graph is
        :func:`~windswarm.swarm.graph.knn`'s; the builder only makes it faster).
    """

    features: torch.Tensor
    positions: torch.Tensor
    tracking_error: torch.Tensor
    k: int = field(repr=False)
    graph_builder: RunningKnn | None = field(default=None, repr=False)

    @cached_property
    def _graph(self) -> tuple[torch.Tensor, torch.Tensor]:
        # built on first use: controllers that ignore the graph do not pay for it
        return (self.graph_builder or knn)(self.positions, self.k)

    @property
    def neighbors(self) -> torch.Tensor:
        """LongTensor (E, n, k): the k robots nearest to each robot, nearest first."""
        return self._graph[0]

    @property
    def rel_pos(self) -> torch.Tensor:
        """Tensor (E, n, k, 2): ``r_j - r_i`` from measured positions, m."""
        return self._graph[1]


class StepInfo(Mapping[str, torch.Tensor]):
    """What :meth:`SwarmEnv.step` reports beside the observation, as a read-only mapping.

    Each tensor is made from the step's host arrays on first access and kept: a training
    loop that never reads them does not pay for their copies.
    """

    def __init__(self, **makers: Callable[[], torch.Tensor]) -> None:
        self._makers, self._made = makers, {}

    def __getitem__(self, key: str) -> torch.Tensor:
        if key not in self._made:
            self._made[key] = self._makers[key]()
        return self._made[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)


def env_generators(seed: int, env_ids: range, stream: int) -> list[torch.Generator]:
    """One CPU generator per environment, seeded from (seed, environment id, stream)."""
    gens = []
    for env_id in env_ids:
        state = np.random.SeedSequence([seed, env_id, stream]).generate_state(1, np.uint64)[0]
        gens.append(torch.Generator().manual_seed(int(state)))
    return gens


class SwarmEnv:
    """E robot teams in wind fields, stepped in lockstep.

    Parameters
    ----------
    cfg : SwarmConfig
        Simulator, sensor, state and reward settings.
    winds : WindBank
        The fields to draw from (one split); the environment's tensors are on its device
        (the simulation itself runs on the host). Its window must cover episode time
        ``[0, episode_steps * dt]`` s.
    num_envs : int
        Number E of environments.
    seed : int
        Root seed. Environment ``i`` draws from streams seeded by ``(seed, first_env + i)``,
        so its episodes do not depend on the other environments of the batch.
    first_env : int, optional
        Global id of environment 0; ``SwarmEnv(cfg, winds, 1, seed, first_env=i)`` runs
        exactly environment ``i`` of a larger batch.

    Attributes
    ----------
    n, k, num_envs, obs_dim : int
        Robots per team, neighbours per robot (``min(cfg.k, n - 1)``), environments,
        features per robot.
    force_bound : float
        Per-axis bound of the compensation force, N.
    field_index : LongTensor, shape (E,)
        Field of each environment in ``winds`` for the current episode.
    position, velocity : Tensor, shape (E, n, 2)
        True state, m and m/s (privileged: for recording and the oracle).
    wind, drag : Tensor, shape (E, n, 2)
        Wind at the robots (m/s) and its drag on them (N) at the current state; ``drag``
        is what the next step applies with ``drag_update="step"`` (privileged).
    targets : Targets
        Desired trajectories of the current episode.
    """

    def __init__(
        self, cfg: SwarmConfig, winds: WindBank, num_envs: int, seed: int, first_env: int = 0
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs = {num_envs}: must be >= 1")
        horizon = cfg.episode_steps * cfg.dt
        if winds.t0 > 0 or winds.t_end < horizon - 1e-9:
            raise ValueError(
                f"the wind window [{winds.t0:g}, {winds.t_end:g}] s does not cover an episode "
                f"[0, {horizon:g}] s ({cfg.episode_steps} steps of {cfg.dt:g} s)"
            )
        self.extent = (cfg.side - 1) * cfg.spacing
        if self.extent > min(winds.lx, winds.ly):
            raise ValueError(
                f"a {cfg.side} x {cfg.side} lattice of spacing {cfg.spacing} m spans "
                f"{self.extent:g} m and does not fit in the {winds.lx:g} x {winds.ly:g} m domain"
            )
        self.cfg, self.winds, self.num_envs = cfg, winds, num_envs
        self.n, self.k = cfg.n, min(cfg.k, cfg.n - 1)
        self.obs_dim = 9 if cfg.state_prev_compensation else 7
        self.force_bound = cfg.force_bound
        self.device = winds.device
        self._env_ids = range(first_env, first_env + num_envs)
        self._seed(seed)
        self._lattice = lattice(cfg.side, cfg.spacing)  # (n, 2)
        self._beta = np.array(cfg.reward_weights, dtype=np.float64)[:, None, None]  # (4, 1, 1)
        # factors of (v, u_tt) in x_sim: dt on the velocity (position rows), dt / m on the force
        sim_gain = [cfg.dt, cfg.dt, cfg.dt / cfg.mass, cfg.dt / cfg.mass]
        self._sim_gain = np.array(sim_gain)[:, None, None]  # (4, 1, 1)
        # the position prediction's weight of u_tt: 0 in eq. sim, c_N dt^2 / m with substeps
        self._b_pos = None
        if cfg.prediction == "substep":
            self._b_pos = held_position_factor(cfg.substeps) * cfg.dt**2 / cfg.mass
        self._step: int | None = None

    # ------------------------------------------------------------------ episode

    def reset(self, fields: torch.Tensor | None = None, seed: int | None = None) -> Observation:
        """Start new episodes: draw fields and formation placements, place the robots.

        Parameters
        ----------
        fields : LongTensor, shape (E,), optional
            Field of each environment (indices into ``winds``) instead of random draws.
            The random draws are made either way, so later episodes do not change.
        seed : int, optional
            Reseed every stream first, as ``SwarmEnv(..., seed=seed)`` would (for
            evaluations that must see the same episodes whatever ran before).

        Returns
        -------
        Observation
            With ``e = 0`` (no previous step).
        """
        cfg, E = self.cfg, self.num_envs
        if seed is not None:
            self._seed(seed)
        # per environment, in this order: its field, then the corner (2) and angle (1)
        draws = [
            (
                torch.randint(self.winds.num_fields, (1,), generator=g),
                torch.rand(3, generator=g, dtype=torch.float64),
            )
            for g in self._episode_gens
        ]
        field_index = torch.cat([f for f, _ in draws])
        if fields is not None:
            field_index = torch.as_tensor(fields, dtype=torch.long).reshape(-1)
            if field_index.shape != (E,) or not (
                0 <= int(field_index.min()) and int(field_index.max()) < self.winds.num_fields
            ):
                raise ValueError(
                    f"fields must be {E} indices in [0, {self.winds.num_fields}), got {fields}"
                )
        self._fields = field_index.numpy()
        self.field_index = field_index.to(self.device)
        u = torch.stack([d for _, d in draws])  # (E, 3) uniforms
        room = torch.tensor([self.winds.lx, self.winds.ly], dtype=torch.float64) - self.extent
        corner = u[:, :2] * room  # (E, 2) m
        start = corner[:, None, :] + self._lattice  # (E, n, 2)
        angles = (2 * math.pi * u[:, 2]).tolist()
        self.targets = Targets(start, angles, cfg)
        self._step = 0
        r_d, v_d, _ = self.targets.at_host(0)
        self._position = r_d.copy()  # (2, E, n) m, true
        self._velocity = np.repeat(v_d, self.n, axis=2)  # (2, E, n) m/s, true
        self._compensation = np.zeros_like(self._position)
        self._graph_builder = RunningKnn(E, self.n)
        self._noise.restart()
        self._sense()
        return self._observe(np.zeros((4, E, self.n)))

    def step(self, compensation: torch.Tensor) -> tuple[Observation, torch.Tensor, bool, StepInfo]:
        """Advance one control step.

        Parameters
        ----------
        compensation : Tensor, shape (E, n, 2)
            Compensation force f_c, N; clipped per axis to ``±force_bound``.

        Returns
        -------
        obs : Observation
        reward : Tensor, shape (E, n), float32
            ``-|| beta (.) e ||_1`` per robot (``-|| beta (.) e ||_2`` with ``reward_norm="l2"``).
        done : bool
            True after ``episode_steps`` steps (all environments run in lockstep).
        info : StepInfo
            A mapping of tensors, each made on first access: the forces over the step,
            (E, n, 2) in N, ``tracking`` (u_tt), ``compensation`` (clipped f_c) and
            ``drag`` (the true drag; its mean over the substeps with
            ``drag_update="substep"``); and ``position_error``, (E, n) in m, the true
            ``||r_d - r||`` after the step.
        """
        cfg = self.cfg
        if self._step is None or self._step >= cfg.episode_steps:
            raise RuntimeError("step() called before reset() or after the episode ended")
        f_c_in = self._compensation_array(compensation)
        f_c_in = np.minimum(np.maximum(f_c_in, -self.force_bound), self.force_bound)  # clamp
        f_c = components_first(f_c_in)
        r_true, v_true = self._position, self._velocity  # before the step (never changed in place)
        u = self._u_tt + f_c  # (2, E, n) N, held over the step
        if cfg.drag_update == "step":
            f_drag = self._drag
            a = (u + f_drag) / cfg.mass
            self._position, self._velocity = euler_held(
                self._position, self._velocity, a, cfg.dt, cfg.substeps
            )
        else:
            f_drag = self._integrate_substeps(u)

        measured_prev, u_tt_prev = self._measured, self._u_tt
        self._step += 1
        self._compensation = f_c
        self._sense()

        if cfg.prediction_state == "measured":
            x_prev, v_prev = measured_prev[:4], measured_prev[2:4]
        else:
            x_prev, v_prev = np.concatenate([r_true, v_true]), v_true
        # eq. sim, both halves in one product and one sum: x_sim = x~ + (dt v~, dt/m u_tt)
        x_sim = x_prev + np.concatenate([v_prev, u_tt_prev]) * self._sim_gain  # (4, E, n)
        if self._b_pos is not None:
            x_sim[:2] += self._b_pos * u_tt_prev
        e = x_sim - self._measured[:4]  # (4, E, n) eq. displacement_vector
        weighted = self._beta * e
        weighted = np.abs(weighted) if cfg.reward_norm == "l1" else weighted * weighted
        norm = weighted[0] + weighted[1] + weighted[2] + weighted[3]  # in this order
        if cfg.reward_norm == "l2":
            norm = sqrt(norm)
        if cfg.reward_scale != 1.0:
            norm = cfg.reward_scale * norm
        r_err = self._r_d - self._position
        info = StepInfo(
            tracking=lambda: self._vectors(u_tt_prev),
            compensation=lambda: self._tensor(f_c_in),
            drag=lambda: self._vectors(f_drag),
            position_error=lambda: self._tensor(magnitude(r_err, axis=0)),
        )
        done = self._step == cfg.episode_steps
        return self._observe(e), self._tensor((-norm).astype(np.float32)), done, info

    def _compensation_array(self, compensation: torch.Tensor | np.ndarray) -> np.ndarray:
        """The controller's force as a float64 array (E, n, 2), N; refused unless finite.

        NaN and +-inf are refused alike, naming the step, environment, robot and axis: a
        clip would turn an infinite force into the bound and hide a broken controller.
        """
        step = f"SwarmEnv.step (step {self._step + 1} of {self.cfg.episode_steps})"
        if isinstance(compensation, torch.Tensor):
            f_c = compensation.detach().to("cpu", torch.float64).numpy()
        elif isinstance(compensation, np.ndarray) and compensation.dtype.kind in "fiu":
            f_c = compensation.astype(np.float64, copy=False)  # NumPy: accepted as is
        else:
            raise TypeError(
                f"{step}: the compensation force must be a torch.Tensor or a NumPy array of "
                f"shape {(self.num_envs, self.n, 2)} (E, n, 2) in N; the controller returned "
                f"{type(compensation).__name__}"
                + (f" of dtype {compensation.dtype}" if hasattr(compensation, "dtype") else "")
            )
        if f_c.shape != (self.num_envs, self.n, 2):
            raise ValueError(
                f"{step}: compensation must have shape {(self.num_envs, self.n, 2)} (E, n, 2), "
                f"got {tuple(f_c.shape)}"
            )
        # a finite sum proves every entry finite; the exact test runs only when it is not
        if not math.isfinite(f_c.sum()) and not np.isfinite(f_c).all():
            bad = ~np.isfinite(f_c)
            e, i, axis = (int(j) for j in np.argwhere(bad)[0])
            kinds = ", ".join(
                f"{int(m.sum())} {name}"
                for name, m in (
                    ("NaN", np.isnan(f_c)),
                    ("+inf", np.isposinf(f_c)),
                    ("-inf", np.isneginf(f_c)),
                )
                if m.any()
            )
            raise FloatingPointError(
                f"{step}: the compensation force has {int(bad.sum())} non-finite value(s), "
                f"first at environment {e}, robot {i}: the controller made them ({kinds}; "
                f"the first is {f_c[e, i, axis]} on axis {'xy'[axis]}; a force must be finite: "
                f"only a finite one is clipped to +-{self.force_bound:g} N)"
            )
        return f_c

    # ------------------------------------------------------------------ privileged views

    @property
    def position(self) -> torch.Tensor:
        """True positions, (E, n, 2), m (privileged)."""
        return self._vectors(self._position)

    @property
    def velocity(self) -> torch.Tensor:
        """True velocities, (E, n, 2), m/s (privileged)."""
        return self._vectors(self._velocity)

    @property
    def wind(self) -> torch.Tensor:
        """Wind at the robots, (E, n, 2), m/s (privileged)."""
        return self._vectors(self._wind)

    @property
    def drag(self) -> torch.Tensor:
        """Drag of the wind at the current state, (E, n, 2), N: what the next step applies
        with ``drag_update="step"`` (privileged)."""
        return self._vectors(self._drag)

    @property
    def time(self) -> float:
        """Episode time of the current state, s."""
        return (self._step or 0) * self.cfg.dt

    @property
    def target_position(self) -> torch.Tensor:
        """r_d at the current step, (E, n, 2), m."""
        return self._vectors(self._r_d)

    @property
    def target_velocity(self) -> torch.Tensor:
        """v_d at the current step, (E, n, 2), m/s."""
        return self._vectors(self._v_d).expand(-1, self.n, -1)

    # ------------------------------------------------------------------ internals

    def _seed(self, seed: int) -> None:
        cfg = self.cfg
        self._episode_gens = env_generators(seed, self._env_ids, EPISODE_STREAM)
        std = (cfg.noise_position, cfg.noise_velocity, cfg.noise_pressure)
        noise_gens = env_generators(seed, self._env_ids, NOISE_STREAM)
        self._noise = NoiseStream(noise_gens, cfg.n, std)

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        # shared with the CPU tensor handed out (the state is never changed in place),
        # copied to any other device
        tensor = torch.from_numpy(array)
        return tensor if self.device.type == "cpu" else tensor.to(self.device)

    def _vectors(self, array: np.ndarray, dtype: type | None = None) -> torch.Tensor:
        # a (C, E, n) host array as the (E, n, C) tensor of the interface
        return self._tensor(components_last(array, dtype))

    def _integrate_substeps(self, u: np.ndarray) -> np.ndarray:
        # drag re-evaluated at every substep; returns its mean over the step (N)
        cfg = self.cfg
        h = cfg.dt / cfg.substeps
        f_sum = np.zeros_like(u)
        for j in range(cfg.substeps):
            if j == 0:
                f_j = self._drag  # sampled at the step's start by _sense()
            else:
                t_j = (self._step + j / cfg.substeps) * cfg.dt
                wind = self.winds.sample_host(self._fields, t_j, self._position)[:2]
                rel_wind = wind.astype(np.float64) - self._velocity
                f_j = drag_force(rel_wind, cfg.drag_factor, axis=0)
            f_sum = f_sum + f_j
            a = (u + f_j) / cfg.mass
            self._position, self._velocity = euler_substep(self._position, self._velocity, a, h)
        return f_sum / cfg.substeps

    def _sense(self) -> None:
        # wind at the true state, the drag the next step will feel, the noisy
        # measurements and the tracking force computed from them
        cfg = self.cfg
        sample = self.winds.sample_host(self._fields, self.time, self._position)
        sample = sample.astype(np.float64)
        # a finite sum proves every entry finite; the exact test runs only when it is not
        # (NaN or inf in the data, or an overflowing sum)
        if not math.isfinite(sample.sum()) and not np.isfinite(sample).all():
            raise self._wind_error(sample)
        self._wind = sample[:2]  # (2, E, n) m/s
        rel_wind = self._wind - self._velocity
        self._drag = drag_force(rel_wind, cfg.drag_factor, axis=0)  # (2, E, n) N
        p = pressure(cfg.pressure_model, sample[2], rel_wind, cfg.air_density, axis=0)
        measured = np.concatenate([self._position, self._velocity, p[None]])  # (5, E, n)
        noise = self._noise.draw()
        self._measured = measured if noise is None else measured + noise
        self._r_d, self._v_d, a_d = self.targets.at_host(self._step)
        self._tracking_error = self._r_d - self._measured[:2]
        self._u_tt = cfg.mass * (
            cfg.kp * self._tracking_error + cfg.kd * (self._v_d - self._measured[2:4]) + a_d
        )  # (2, E, n) N, eq. u_tt

    def _wind_error(self, sample: np.ndarray) -> FloatingPointError:
        # name the wind file and frame behind a non-finite sample (the positions are finite:
        # the sampler refuses non-finite queries)
        winds, t = self.winds, self.time
        var, env, robot = (int(j) for j in np.argwhere(~np.isfinite(sample))[0])
        field = int(self._fields[env])
        field_id = winds.ids[field]
        k0 = min(max(int(math.floor((t - winds.t0) / winds.dt)), 0), winds.num_frames - 2)
        bad = [k for k in (k0, k0 + 1) if not bool(torch.isfinite(winds.data[field, k, var]).all())]
        frames = " and ".join(f"{k} (t = {winds.t0 + k * winds.dt:g} s)" for k in bad)
        where = f"frame {frames}" if bad else f"frames {k0} and {k0 + 1}"
        return FloatingPointError(
            f"non-finite wind: {VARIABLES[var]} sampled at t = {t:g} s for environment {env}, "
            f"robot {robot}, comes from wind field id {field_id} (file wind_{field_id:03d}.nc), "
            f"{where}, which holds NaN or inf; check the file with `windswarm verify`"
        )

    def _observe(self, e: np.ndarray) -> Observation:
        parts = [e, self._measured[2:5]]  # e || v~ || p~
        if self.cfg.state_prev_compensation:
            parts.append(self._compensation)
        return Observation(
            features=self._vectors(np.concatenate(parts), np.float32),
            positions=self._vectors(self._measured[:2], np.float32),
            tracking_error=self._vectors(self._tracking_error, np.float32),
            k=self.k,
            graph_builder=self._graph_builder,
        )
