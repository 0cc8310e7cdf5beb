"""Actor and critics of the soft actor-critic (:mod:`windswarm.agents.policy`)
============================================================================

Sec. III of the paper: an encoder (GCNN or per-robot MLP) computes ``h_i^L``; a small
MLP decoder (hidden 64 and 16, ReLU, linear output) turns it into

- for the actor, the mean ``mu_i`` and log-std of a diagonal Gaussian; the sample is
  squashed by ``tanh`` into ``[-1, 1]^2`` and the environment multiplies it by the
  compensation bound (N, per axis); at evaluation the action is ``tanh(mu_i)``;
- for each critic, one value ``Q_i(s, a)`` per robot from the node input ``s_i || a_i``.

The two critics are separate networks with separate heads (the authors' code let both
share Q1's output layers; that defect is not reproduced).

Actions are handled in the unit box: the replay buffer, the critics and
``log pi`` all see ``a in [-1, 1]^2``; only the environment sees newtons.

.. autosummary::

   Normalizer      fixed affine input scaling, fitted once on the random seed steps
   Actor           tanh-squashed Gaussian policy per robot
   SoftQNetwork    Q(s, a) per robot
   squashed_gaussian_log_prob
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from windswarm.agents.gcnn import Graph
from windswarm.agents.mlp import mlp
from windswarm.swarm.rng import check_generator

LOG_STD_MAX = 2.0
LOG_STD_MIN = -5.0
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


class Normalizer(nn.Module):
    """``(x - loc) / scale`` per feature; identity until :meth:`fit` is called.

    The statistics are buffers, so they travel with the weights in a checkpoint.
    """

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.register_buffer("loc", torch.zeros(dim))
        self.register_buffer("scale", torch.ones(dim))

    @torch.no_grad()
    def fit(self, x: Tensor, min_scale: float = 1e-6) -> None:
        """Set ``loc``/``scale`` to the mean/std of ``x`` (..., dim) over all leading axes."""
        flat = x.reshape(-1, x.shape[-1]).to(self.loc)
        self.loc.copy_(flat.mean(0))
        self.scale.copy_(flat.std(0).clamp_min(min_scale))

    def forward(self, x: Tensor) -> Tensor:
        return (x - self.loc) / self.scale


def squashed_gaussian_log_prob(x: Tensor, mean: Tensor, log_std: Tensor) -> Tensor:
    """``log pi(tanh(x))`` of a diagonal Gaussian pushed through ``tanh``.

    ``log N(x; mean, std) - log(1 - tanh(x)^2)``, the Jacobian term in the stable form
    ``2 (log 2 - x - softplus(-2 x))`` (Haarnoja et al. 2018, appendix C).

    Parameters
    ----------
    x : Tensor, shape (..., d)
        Pre-squash sample.
    mean, log_std : Tensor, shape (..., d)

    Returns
    -------
    Tensor, shape (...)
        Log-density of ``a = tanh(x)`` in the unit box, nats.
    """
    z = (x - mean) * torch.exp(-log_std)
    log_normal = -0.5 * z.pow(2) - log_std - _HALF_LOG_2PI
    log_det = 2.0 * (math.log(2.0) - x - F.softplus(-2.0 * x))  # log(1 - tanh(x)^2)
    return (log_normal - log_det).sum(-1)


class Actor(nn.Module):
    """Per-robot tanh-squashed Gaussian policy ``pi(a_i | s)``.

    Parameters
    ----------
    encoder : nn.Module
        :class:`~windswarm.agents.gcnn.GCNNEncoder` or :class:`~windswarm.agents.mlp.MLPEncoder`
        built with ``in_dim = obs_dim``.
    obs_dim : int
        Node input width F.
    action_dim : int
        2 (a planar force).
    decoder : tuple of int
        Hidden widths of the decoder (the paper: 64, 16).
    """

    def __init__(
        self,
        encoder: nn.Module,
        obs_dim: int,
        action_dim: int = 2,
        decoder: tuple[int, ...] = (64, 16),
    ) -> None:
        super().__init__()
        self.obs_norm = Normalizer(obs_dim)
        self.encoder = encoder
        self.decoder = mlp(encoder.out_dim, decoder, 2 * action_dim)  # -> mu || log_std

    def forward(self, obs: Tensor, graph: Graph | None) -> tuple[Tensor, Tensor]:
        """obs: (B, n, F) -> mean, log_std, each (B, n, action_dim); log_std in [-5, 2]."""
        h = self.encoder(self.obs_norm(obs), graph)  # (B, n, c_L)
        out = self.decoder(h.reshape(-1, h.shape[-1]))  # on rows (B n, c_L): plain addmm
        # contiguous halves: on strided views the elementwise ops below run 6x slower
        mean, log_std = (p.contiguous() for p in out.view(*h.shape[:-1], -1).chunk(2, dim=-1))
        log_std = torch.tanh(log_std)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (log_std + 1)  # From SpinUp
        return mean, log_std

    def get_action(
        self, obs: Tensor, graph: Graph | None, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor, Tensor]:
        """Sample with the reparameterisation trick.

        Returns
        -------
        action : Tensor, shape (B, n, action_dim)
            ``tanh(mu + std eps)`` in the unit box.
        log_prob : Tensor, shape (B, n)
            ``log pi(action | s)`` per robot, nats.
        mean_action : Tensor, shape (B, n, action_dim)
            The deterministic action ``tanh(mu)`` used at evaluation.

        Raises
        ------
        GeneratorDeviceError
            If ``generator`` is on another device than the networks.
        """
        check_generator(generator, obs.device, "Actor.get_action exploration noise")
        mean, log_std = self(obs, graph)
        eps = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        x_t = mean + log_std.exp() * eps  # for reparameterization trick (mean + std * N(0,1))
        action = torch.tanh(x_t)
        log_prob = squashed_gaussian_log_prob(x_t, mean, log_std)
        return action, log_prob, torch.tanh(mean)


class SoftQNetwork(nn.Module):
    """Per-robot soft Q-function ``Q_i(s, a)`` with node input ``s_i || a_i``.

    Parameters
    ----------
    encoder : nn.Module
        Built with ``in_dim = obs_dim + action_dim``.
    obs_dim, action_dim : int
    decoder : tuple of int
        Hidden widths of the decoder (64, 16); a single linear output neuron follows.
    """

    def __init__(
        self,
        encoder: nn.Module,
        obs_dim: int,
        action_dim: int = 2,
        decoder: tuple[int, ...] = (64, 16),
    ) -> None:
        super().__init__()
        self.obs_norm = Normalizer(obs_dim)
        self.encoder = encoder
        self.decoder = mlp(encoder.out_dim, decoder, 1)

    def forward(self, obs: Tensor, action: Tensor, graph: Graph | None) -> Tensor:
        """obs: (B, n, F), action: (B, n, action_dim) in [-1, 1] -> Q: (B, n)."""
        x = torch.cat([self.obs_norm(obs), action], dim=-1)  # H^0' = [s_i || a_i]
        h = self.encoder(x, graph)  # (B, n, c_L)
        return self.decoder(h.reshape(-1, h.shape[-1])).view(h.shape[:-1])  # (B, n)
