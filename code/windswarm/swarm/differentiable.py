"""The simulator step with gradients (:mod:`windswarm.swarm.differentiable`)
=========================================================================

:class:`DifferentiableSwarm` is :class:`~windswarm.swarm.env.SwarmEnv`'s step written in
torch float64 with autograd, for policy optimisation by back-propagation through time.
It repeats the environment step for step (module docstring of :mod:`windswarm.swarm.env`):

1. ``u = u_tt + clip(f_c, ±force_bound)`` held over the step, ``substeps`` explicit-Euler
   substeps, the drag of the wind at the step's start held (``drag_update="step"``) or
   re-sampled every substep;
2. wind and pressure (static, or dynamic ``0.5 rho |w - v|^2``) at the new positions, the
   sensor noise added, the tracking force ``u_tt`` from the measured state;
3. ``x_sim`` (``prediction`` ``paper`` or ``substep``, from the previous ``measured`` or
   ``true_state``), ``e = x_sim - x~``, ``s_i = e || v~ || p~`` and the reward
   ``-|| beta (.) e ||``.

Two things make it differentiable where the environment is not:

- the wind at the robots: its *value* is the environment's own sample
  (:meth:`~windswarm.wind.sampler.WindBank.sample`, the stored float32 nodes), its
  *gradient* that of the same bilinear-in-space, linear-in-time interpolant evaluated in
  float64 (``value = w64 + (w_bank - w64).detach()``): piecewise linear in the position,
  so the derivative is the cell's slope;
- the sensor noise is an input (:func:`episode_noise` draws the environment's own seeded
  sequence), so the trajectory is a function of the actions alone.

The result agrees with the environment to rounding (tests/swarm/test_differentiable.py:
1e-9 in float64 on positions, velocities, measured state, features and rewards).

.. autosummary::

   SimState             the state of a batch after a reset or a step (tensors, (E, n, C))
   DifferentiableSwarm  reset from a real environment, step with autograd
   episode_noise        the sensor noise of an episode, as the environment draws it
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.dynamics import held_position_factor
from windswarm.swarm.env import NOISE_STREAM, SwarmEnv, env_generators
from windswarm.swarm.formation import Targets
from windswarm.swarm.graph import knn
from windswarm.swarm.sensors import NoiseStream
from windswarm.wind.sampler import WindBank


def episode_noise(cfg: SwarmConfig, seed: int, env_ids: range, steps: int) -> Tensor | None:
    """The sensor noise of the first episode of ``SwarmEnv(cfg, ..., seed, first_env)``.

    Parameters
    ----------
    cfg : SwarmConfig
        Gives ``n`` and the noise standard deviations.
    seed : int
        The environment's root seed (or the ``seed`` of ``reset(seed=...)``).
    env_ids : range
        Global ids of the environments, ``range(first_env, first_env + E)``.
    steps : int
        Steps of the episode; ``steps + 1`` draws are made (the reset's and each step's).

    Returns
    -------
    Tensor, shape (steps + 1, E, n, 5), float64, or None without noise
        x, y (m), vx, vy (m/s), p (Pa) of each draw.
    """
    std = (cfg.noise_position, cfg.noise_velocity, cfg.noise_pressure)
    stream = NoiseStream(env_generators(seed, env_ids, NOISE_STREAM), cfg.n, std)
    if not stream.enabled:
        return None
    draws = [torch.from_numpy(stream.draw().copy()) for _ in range(steps + 1)]  # (5, E, n)
    return torch.stack(draws).permute(0, 2, 3, 1).contiguous()


@dataclass
class SimState:
    """State of E teams after a reset or a step; vectors (E, n, 2), float64.

    Attributes
    ----------
    step : int
        Control steps taken.
    position, velocity : Tensor
        True state, m and m/s.
    measured : Tensor, shape (E, n, 5)
        Measured position (m), velocity (m/s) and pressure (Pa).
    drag : Tensor
        Drag of the wind at the current state, N (what the next step holds).
    u_tt : Tensor
        Tracking force computed from the measured state, N.
    compensation : Tensor
        The last clipped compensation force, N (zero after a reset).
    features : Tensor, shape (E, n, F)
        ``e || v~ || p~`` (|| f_c with ``state_prev_compensation``).
    reward : Tensor, shape (E, n)
        Reward of the last step (zero after a reset).
    position_error : Tensor, shape (E, n)
        ``||r_d - r||`` at the current state, m.
    """

    step: int
    position: Tensor
    velocity: Tensor
    measured: Tensor
    drag: Tensor
    u_tt: Tensor
    compensation: Tensor
    features: Tensor
    reward: Tensor
    position_error: Tensor

    def detach(self) -> SimState:
        """The same state cut from the graph (the start of a truncated BPTT window)."""
        values = {k: v.detach() if isinstance(v, Tensor) else v for k, v in vars(self).items()}
        return SimState(**values)

    def graph(self, k: int) -> tuple[Tensor, Tensor]:
        """The environment's kNN graph of the measured positions: neighbour indices (E, n, k)
        from the float32 positions it hands out, and ``r_ij`` (E, n, k, 2) in float64 with
        gradients, m."""
        pos = self.measured[..., :2]
        neighbors, _ = knn(pos.detach().float(), k)
        E, n, kk = neighbors.shape
        flat = neighbors.reshape(E, n * kk, 1).expand(-1, -1, 2)
        rel_pos = pos.gather(1, flat).view(E, n, kk, 2) - pos[:, :, None, :]
        return neighbors, rel_pos


class DifferentiableSwarm:
    """E teams of :class:`SwarmEnv`, stepped with autograd.

    A real :class:`SwarmEnv` of the same settings, winds and environment ids draws each
    episode's fields and placements (:meth:`reset`); the step is this class's own.

    Parameters
    ----------
    cfg : SwarmConfig
        The simulator's settings.
    winds : WindBank
        The fields to draw from (on the CPU).
    num_envs : int
        Number E of teams.
    first_env : int, optional
        Global id of team 0, as for :class:`SwarmEnv`.
    """

    def __init__(
        self, cfg: SwarmConfig, winds: WindBank, num_envs: int, first_env: int = 0
    ) -> None:
        self.cfg, self.winds, self.num_envs = cfg, winds, num_envs
        self.env = SwarmEnv(cfg, winds, num_envs, seed=0, first_env=first_env)
        self.n, self.k = self.env.n, self.env.k
        self.force_bound = cfg.force_bound
        self._env_ids = range(first_env, first_env + num_envs)
        self._beta = torch.tensor(cfg.reward_weights, dtype=torch.float64)  # (4,)
        self._c_n = held_position_factor(cfg.substeps)
        self._nodes = winds.data.cpu()  # (F, T, 3, ny, nx), the bank's dtype (no float64 copy)
        self._cell = (winds.lx / winds.nx, winds.ly / winds.ny)  # m
        self._noise: Tensor | None = None
        self._fields = torch.zeros(num_envs, dtype=torch.long)

    @property
    def targets(self) -> Targets:
        """Desired trajectories of the current episodes."""
        return self.env.targets

    @property
    def field_index(self) -> Tensor:
        """Field of each team in ``winds``, LongTensor (E,)."""
        return self._fields

    # ------------------------------------------------------------------ episode

    def reset(self, seed: int, fields: Tensor | None = None) -> SimState:
        """Start the episodes of ``SwarmEnv(cfg, winds, E, seed, first_env).reset(fields)``.

        Parameters
        ----------
        seed : int
            Root seed of the episodes and of their sensor noise.
        fields : LongTensor, shape (E,), optional
            Field of each team (indices into ``winds``) instead of random draws.
        """
        env = self.env
        env.reset(fields, seed=seed)
        self._noise = episode_noise(self.cfg, seed, self._env_ids, self.cfg.episode_steps)
        self._fields = env.field_index.cpu()
        position, velocity = env.position.clone(), env.velocity.clone()
        measured, drag, u_tt, error = self._sense(0, position, velocity)
        zeros = torch.zeros_like(position)
        e = torch.zeros(*position.shape[:2], 4, dtype=torch.float64)
        features = self._features(e, measured, zeros)
        reward = torch.zeros_like(error)
        return SimState(0, position, velocity, measured, drag, u_tt, zeros, features, reward, error)

    def step(self, state: SimState, compensation: Tensor) -> SimState:
        """Advance one control step.

        Parameters
        ----------
        state : SimState
        compensation : Tensor, shape (E, n, 2)
            f_c, N (any float dtype, with gradients); clipped per axis to ``±force_bound``.
        """
        cfg = self.cfg
        if state.step >= cfg.episode_steps:
            raise RuntimeError("DifferentiableSwarm.step: the episode has ended")
        f_c = compensation.to(torch.float64).clamp(-self.force_bound, self.force_bound)
        u = state.u_tt + f_c  # N, held over the step
        r, v = state.position, state.velocity
        if cfg.drag_update == "step":
            a = (u + state.drag) / cfg.mass
            r_new = r + cfg.dt * v + (self._c_n * cfg.dt**2) * a  # dynamics.euler_held
            v_new = v + cfg.dt * a
        else:  # drag re-evaluated at every substep, the first from the step's start
            h, r_new, v_new = cfg.dt / cfg.substeps, r, v
            for j in range(cfg.substeps):
                if j == 0:
                    f_j = state.drag
                else:
                    t_j = (state.step + j / cfg.substeps) * cfg.dt
                    f_j = self._drag(self._sample(t_j, r_new)[..., :2] - v_new)
                a = (u + f_j) / cfg.mass
                r_new, v_new = r_new + h * v_new, v_new + h * a  # dynamics.euler_substep
        step = state.step + 1
        measured, drag, u_tt, error = self._sense(step, r_new, v_new)

        if cfg.prediction_state == "measured":
            x_prev, v_prev = state.measured[..., :4], state.measured[..., 2:4]
        else:
            x_prev, v_prev = torch.cat([r, v], dim=-1), v
        # eq. sim: x_sim = x~ + (dt v~, dt/m u_tt); the substep prediction adds c_N dt^2/m u_tt
        x_sim = x_prev + torch.cat([cfg.dt * v_prev, (cfg.dt / cfg.mass) * state.u_tt], dim=-1)
        if cfg.prediction == "substep":
            b_pos = self._c_n * cfg.dt**2 / cfg.mass
            x_sim = x_sim + torch.cat([b_pos * state.u_tt, torch.zeros_like(v_prev)], dim=-1)
        e = x_sim - measured[..., :4]  # (E, n, 4) eq. displacement_vector
        weighted = self._beta * e
        if cfg.reward_norm == "l1":
            norm = weighted.abs().sum(-1)
        else:
            norm = torch.sqrt((weighted * weighted).sum(-1))
        reward = -cfg.reward_scale * norm  # (E, n)
        features = self._features(e, measured, f_c)
        return SimState(step, r_new, v_new, measured, drag, u_tt, f_c, features, reward, error)

    # ------------------------------------------------------------------ internals

    def _drag(self, rel_wind: Tensor) -> Tensor:
        speed = torch.sqrt(rel_wind[..., 0] ** 2 + rel_wind[..., 1] ** 2)
        return (self.cfg.drag_factor * speed)[..., None] * rel_wind  # dynamics.drag_force

    def _sample(self, t: float, xy: Tensor) -> Tensor:
        """(u, v, p) at ``xy`` (E, n, 2) and time ``t`` (s): the bank's value, the float64
        interpolant's gradient."""
        exact = self.winds.sample(self._fields, float(t), xy.detach())  # (E, n, 3)
        exact = exact.to(torch.float64)
        if not xy.requires_grad:
            return exact
        winds = self.winds
        s = min(max((t - winds.t0) / winds.dt, 0.0), winds.num_frames - 1.0)
        k0 = min(int(s // 1), winds.num_frames - 2)
        wt = s - k0
        gx, gy = xy[..., 0] / self._cell[0], xy[..., 1] / self._cell[1]
        ix, iy = gx.detach().floor(), gy.detach().floor()
        wx, wy = (gx - ix)[..., None], (gy - iy)[..., None]  # (E, n, 1), with gradients
        ix0, iy0 = ix.long() % winds.nx, iy.long() % winds.ny
        ix1, iy1 = (ix0 + 1) % winds.nx, (iy0 + 1) % winds.ny
        f = self._fields[:, None].expand_as(ix0)
        out = torch.zeros_like(exact)
        for dk, w_t in ((0, 1.0 - wt), (1, wt)):
            frame = self._nodes[:, k0 + dk].permute(0, 2, 3, 1)  # (F, ny, nx, 3) view

            def node(iy_: Tensor, ix_: Tensor, frame: Tensor = frame) -> Tensor:
                return frame[f, iy_, ix_].to(torch.float64)  # (E, n, 3)

            bottom = node(iy0, ix0) * (1 - wx) + node(iy0, ix1) * wx
            top = node(iy1, ix0) * (1 - wx) + node(iy1, ix1) * wx
            out = out + w_t * (bottom * (1 - wy) + top * wy)
        return out + (exact - out).detach()

    def _sense(
        self, step: int, position: Tensor, velocity: Tensor
    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Measured state (E, n, 5), the drag the next step holds, u_tt (N) and the true
        position error (m) at ``step``."""
        cfg = self.cfg
        sample = self._sample(step * cfg.dt, position)
        rel_wind = sample[..., :2] - velocity
        drag = self._drag(rel_wind)
        if cfg.pressure_model == "static":
            p = sample[..., 2]
        else:
            p = 0.5 * cfg.air_density * (rel_wind[..., 0] ** 2 + rel_wind[..., 1] ** 2)
        measured = torch.cat([position, velocity, p[..., None]], dim=-1)
        if self._noise is not None:
            measured = measured + self._noise[step]
        r_d, v_d, a_d = self.targets.at(step)
        u_tt = cfg.mass * (
            cfg.kp * (r_d - measured[..., :2]) + cfg.kd * (v_d - measured[..., 2:4]) + a_d
        )  # eq. u_tt, N
        diff = r_d - position
        error = torch.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2)
        return measured, drag, u_tt, error

    def _features(self, e: Tensor, measured: Tensor, f_c: Tensor) -> Tensor:
        parts = [e, measured[..., 2:5]]  # e || v~ || p~
        if self.cfg.state_prev_compensation:
            parts.append(f_c)
        return torch.cat(parts, dim=-1)
