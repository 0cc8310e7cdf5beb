"""A cooperative next-step drag predictor (:mod:`windswarm.agents.drag_predictor`)
==============================================================================

Beyond the paper (issue 24): each robot predicts the drag of the coming step from a short
window of one-step disturbance-observer estimates, its own and its neighbours', and
compensates it, ``f_c = -clip(prediction)``.

The one-step estimate of the last step's disturbance is the observer's
(:class:`~windswarm.swarm.controllers.DisturbanceObserver`),
``f_hat[t] = -(m / dt) e_v[t] - f_c[t-1]``. The prediction of the drag over step ``t`` is
a learned residual on the linear extrapolation of that estimate,

    d_hat[t] = f_hat[t] + g (f_hat[t] - f_hat[t-1])
               + sigma_r psi(x_i, (1/k) sum_j phi(x_i, x_ij, r_ij)),

where ``x_i`` is robot i's window of estimates (the latest and its W - 1 one-step
differences) and measured velocity, ``x_ij`` the differences of neighbour j's window from
robot i's and j's own differences, ``r_ij = r~_j - r~_i`` (m) the measured relative
position, and ``phi``, ``psi`` small MLPs; all inputs are standardised with statistics of
the training data (stored in the network). The head of ``psi`` starts at zero, so an
untrained network *is* the extrapolating observer with gain ``g``.

Why not the layers of :mod:`windswarm.agents.gcnn`: the paper's convolution sums
``Theta2 (h_j || r_ij)`` over the neighbours, which splits into ``Theta2_h sum_j h_j +
Theta2_r sum_j r_ij``: a neighbour's features never meet its position, so the layer cannot
tell the upwind neighbour (whose past is the robot's future) from the downwind one. The
edge network ``phi`` sees both together.

``neighbours=False`` is the ablation: the same network with the messages switched off
(the aggregate is zero), so it uses the robot's own history alone.

.. autosummary::

   PredictorArch             the architecture (stored in the checkpoint)
   DragPredictor             the network: history windows + graph -> predicted drag, N
   ObserverHistory           the one-step estimates of the last W steps, per robot
   DragPredictorController   the compensating controller

Training and the checkpoint loader (the ``--factory`` of ``windswarm evaluate``) are in
:mod:`windswarm.training.drag_predictor`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import Tensor, nn

from windswarm.swarm.controllers import CompensationController
from windswarm.swarm.env import Observation, SwarmEnv

NAMES = {True: "drag_predictor", False: "drag_predictor_noneigh"}
LABELS = {
    "drag_predictor": "Cooperative drag predictor",
    "drag_predictor_noneigh": "Drag predictor, no neighbours",
}
FORMAT_NAME = "drag_predictor"  # the ``arch["kind"]`` of its checkpoints


@dataclass(frozen=True)
class PredictorArch:
    """Everything that fixes the predictor's shapes and function.

    Attributes
    ----------
    name : str
        ``drag_predictor`` or ``drag_predictor_noneigh`` (from ``neighbours``).
    window : int
        W, one-step estimates per robot (the latest and W - 1 older ones), count.
    hidden : int
        Width of every hidden layer of ``phi`` and ``psi``.
    neighbours : bool
        Use the neighbours' messages (False: the ablation).
    base_gain : float
        g of the extrapolation the network adds its residual to, dimensionless.
    """

    window: int = 4
    hidden: int = 32
    neighbours: bool = True
    base_gain: float = 1.0

    @property
    def name(self) -> str:
        return NAMES[self.neighbours]

    def as_dict(self) -> dict:
        """The checkpoint's ``arch``: the fields, the name and the kind."""
        return {"kind": FORMAT_NAME, "name": self.name, **asdict(self)}

    @classmethod
    def from_dict(cls, arch: dict) -> PredictorArch:
        if arch.get("kind") != FORMAT_NAME:
            raise ValueError(f"not a drag-predictor architecture: kind {arch.get('kind')!r}")
        return cls(
            int(arch["window"]), int(arch["hidden"]), bool(arch["neighbours"]), arch["base_gain"]
        )


def own_features(history: Tensor, velocity: Tensor) -> Tensor:
    """``x_i``: the latest estimate, its W - 1 one-step differences and the velocity.

    Parameters
    ----------
    history : Tensor, shape (..., W, 2)
        One-step estimates, newest first, N.
    velocity : Tensor, shape (..., 2)
        Measured velocity, m/s.

    Returns
    -------
    Tensor, shape (..., 2 W + 2)
    """
    diffs = history[..., :-1, :] - history[..., 1:, :]  # (..., W - 1, 2) N
    parts = [history[..., 0, :], diffs.flatten(-2), velocity]
    return torch.cat(parts, dim=-1)


def edge_features(history: Tensor, neighbors: Tensor, rel_pos: Tensor) -> Tensor:
    """``x_ij || r_ij``: neighbour j's window less robot i's, j's differences, r_ij.

    Parameters
    ----------
    history : Tensor, shape (B, n, W, 2)
        One-step estimates, newest first, N.
    neighbors : LongTensor, shape (B, n, k)
    rel_pos : Tensor, shape (B, n, k, 2)
        ``r~_j - r~_i``, m.

    Returns
    -------
    Tensor, shape (B, n, k, 2 W + 2 (W - 1) + 2)
    """
    B, n, W, _ = history.shape
    k = neighbors.shape[-1]
    flat = history.flatten(-2)  # (B, n, 2W)
    idx = neighbors.reshape(B, n * k, 1).expand(-1, -1, 2 * W)
    h_j = torch.gather(flat, 1, idx).reshape(B, n, k, W, 2)  # (B, n, k, W, 2)
    relative = (h_j - history[:, :, None]).flatten(-2)  # (B, n, k, 2W) N
    diffs = (h_j[..., :-1, :] - h_j[..., 1:, :]).flatten(-2)  # (B, n, k, 2(W-1)) N
    return torch.cat([relative, diffs, rel_pos.to(history.dtype)], dim=-1)


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.Tanh()]
    return nn.Sequential(*layers[:-1])  # no activation after the last layer


class DragPredictor(nn.Module):
    """Windows of estimates + kNN graph -> predicted drag of the coming step, N.

    Parameters
    ----------
    arch : PredictorArch
    """

    def __init__(self, arch: PredictorArch) -> None:
        super().__init__()
        self.arch = arch
        W, H = arch.window, arch.hidden
        own_dim, edge_dim = 2 * W + 2, 2 * W + 2 * (W - 1) + 2
        self.phi = _mlp([own_dim + edge_dim, H, H])  # message of one edge
        self.psi = _mlp([own_dim + H, H, H, 2])  # node update -> residual
        nn.init.zeros_(self.psi[-1].weight)  # untrained: the extrapolation exactly
        nn.init.zeros_(self.psi[-1].bias)
        # standardisation of the inputs and the residual, from the training data
        self.register_buffer("own_mean", torch.zeros(own_dim))
        self.register_buffer("own_std", torch.ones(own_dim))
        self.register_buffer("edge_mean", torch.zeros(edge_dim))
        self.register_buffer("edge_std", torch.ones(edge_dim))
        self.register_buffer("residual_std", torch.ones(()))

    def base(self, history: Tensor) -> Tensor:
        """The extrapolation ``f_hat[t] + g (f_hat[t] - f_hat[t-1])``, (..., 2), N."""
        return history[..., 0, :] + self.arch.base_gain * (history[..., 0, :] - history[..., 1, :])

    def residual(
        self, history: Tensor, velocity: Tensor, neighbors: Tensor, rel_pos: Tensor
    ) -> Tensor:
        """The network's correction to :meth:`base`, in units of ``residual_std``, (B, n, 2)."""
        x_i = (own_features(history, velocity) - self.own_mean) / self.own_std  # (B, n, F)
        if self.arch.neighbours:
            x_ij = edge_features(history, neighbors, rel_pos)
            x_ij = (x_ij - self.edge_mean) / self.edge_std  # (B, n, k, F_e)
            own = x_i[:, :, None].expand(-1, -1, x_ij.shape[2], -1)
            message = self.phi(torch.cat([own, x_ij], dim=-1)).mean(dim=2)  # (B, n, H)
        else:  # the ablation: no messages
            message = x_i.new_zeros(*x_i.shape[:-1], self.arch.hidden)
        return self.psi(torch.cat([x_i, message], dim=-1))

    def forward(
        self, history: Tensor, velocity: Tensor, neighbors: Tensor, rel_pos: Tensor
    ) -> Tensor:
        """Predicted drag of the coming step, (B, n, 2), N.

        Parameters
        ----------
        history : Tensor, shape (B, n, W, 2)
            One-step estimates of each robot, newest first, N.
        velocity : Tensor, shape (B, n, 2)
            Measured velocities, m/s.
        neighbors : LongTensor, shape (B, n, k)
        rel_pos : Tensor, shape (B, n, k, 2)
            ``r~_j - r~_i``, m.
        """
        correction = self.residual(history, velocity, neighbors, rel_pos)
        return self.base(history) + self.residual_std * correction


class ObserverHistory:
    """The one-step estimates ``f_hat = -(m / dt) e_v - f_c[t-1]`` of the last W steps.

    Call :meth:`update` with each observation (it returns the window, newest first) and
    :meth:`applied` with the compensation that was sent for it. The reset's observation
    (``e = 0``) gives no estimate (the window stays zero); the first estimate fills the
    whole window, so an untrained predictor does not extrapolate from the zeros before it
    (as :class:`~windswarm.swarm.estimators.ExtrapolatingObserver`).
    """

    def __init__(self, env: SwarmEnv, window: int) -> None:
        self.mass, self.dt, self.window = env.cfg.mass, env.cfg.dt, window
        self.history: Tensor | None = None  # (E, n, W, 2) N
        self.previous: Tensor | None = None  # f_c[t-1], N
        self.calls = 0

    def update(self, obs: Observation) -> Tensor:
        e_v = obs.features[..., 2:4]  # m/s
        self.calls += 1
        if self.history is None:  # the reset's observation: e = 0, no estimate yet
            self.previous = torch.zeros_like(e_v)
            self.history = e_v.new_zeros(*e_v.shape[:-1], self.window, 2)
            return self.history
        f_hat = -(self.mass / self.dt) * e_v - self.previous  # (E, n, 2) N
        if self.calls == 2:  # the first estimate: the unknown past is taken as constant
            self.history = f_hat[..., None, :].expand_as(self.history).clone()
        else:
            self.history = torch.cat([f_hat[..., None, :], self.history[..., :-1, :]], dim=-2)
        return self.history

    def applied(self, compensation: Tensor) -> None:
        self.previous = compensation


class DragPredictorController(CompensationController):
    """Compensates the predicted drag: ``f_c = -clip(d_hat)``.

    Parameters
    ----------
    model : DragPredictor
    train_seed : int
        The training seed (the ``seed`` coordinate of its evaluations).
    """

    learned = True
    name = "drag_predictor"

    def __init__(self, model: DragPredictor, train_seed: int = 0) -> None:
        self.model = model.eval()
        self.name = model.arch.name
        self.label = LABELS[self.name]
        self.train_seed = train_seed

    def reset(self, env: SwarmEnv) -> None:
        super().reset(env)
        self.memory = ObserverHistory(env, self.model.arch.window)

    @torch.no_grad()
    def __call__(self, obs: Observation) -> Tensor:
        history = self.memory.update(obs)
        velocity = obs.features[..., 4:6]
        if self.model.arch.neighbours:
            neighbors, rel_pos = obs.neighbors, obs.rel_pos
        else:  # unused: no graph to build
            neighbors = rel_pos = None
        prediction = self.model(history, velocity, neighbors, rel_pos)
        force = (-prediction).clamp(-self.bound, self.bound)
        self.memory.applied(force)
        return force
