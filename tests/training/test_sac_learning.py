"""SAC learns the one compensation whose optimum is known, and doing nothing fails the test.

In a constant, uniform wind ``w`` the robots hold station, nearly at rest, so the drag is
``f_drag = c |w| w`` and the reward ``-|| beta (.) e ||_1`` with ``e_v = -(dt / m) (f_c +
f_drag)`` is maximised by ``f_c = -f_drag``: the unit action ``a* = -c |w| w / f_max``.
Tracking alone (a = 0) leaves the PD controller's offset ``|f_drag| / (m kp)``, 0.54 m here.
"""

import torch

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.env import SwarmEnv
from windswarm.training.checkpoint import load_controller
from windswarm.training.sac import SACConfig, train
from windswarm.wind.sampler import WindBank

WIND = (6.0, -4.0)  # m/s, everywhere and always
SWARM = SwarmConfig(n=4, k=3, episode_steps=60)  # 2 x 2 team, 4 s episodes


def _uniform_bank() -> WindBank:
    data = torch.zeros(1, 3, 3, 8, 8)
    data[:, :, 0], data[:, :, 1] = WIND
    return WindBank(data, t0=0.0, dt=5.0, lx=10.0, ly=10.0)


def _episode(bank: WindBank, controller=None) -> tuple[float, torch.Tensor]:
    """Mean true position error (m) and mean unit action after the first 10 steps."""
    env = SwarmEnv(SWARM, bank, 4, seed=5)
    obs = env.reset()
    if controller is not None:
        controller.reset(env)
    errors, actions = [], []
    for _ in range(SWARM.episode_steps):
        force = controller(obs) if controller is not None else torch.zeros(4, SWARM.n, 2)
        obs, _, _, info = env.step(force)
        errors.append(info["position_error"].mean())
        actions.append(force.mean((0, 1)) / env.force_bound)
    return float(torch.stack(errors).mean()), torch.stack(actions[10:]).mean(0)


def test_sac_learns_to_cancel_a_uniform_wind_and_a_zero_policy_would_fail(tmp_path):
    bank = _uniform_bank()
    cfg = SACConfig(
        total_timesteps=2400,  # 960 updates of 16 team graphs: about 10 s on a free core
        num_envs=4,
        learning_starts=480,
        batch_size=16,
        update_ratio=0.5,
        log_every=480,
        checkpoint_every=10**9,
        eval_every=0,
    )
    out = tmp_path / "full.pt"
    train(cfg, "full", SWARM, out, lambda split: bank, tmp_path / "c.csv", log=lambda m: None)

    w = torch.tensor(WIND)
    optimum = -SWARM.drag_factor * w.norm() * w / SWARM.force_bound  # unit box
    zero_error, zero_action = _episode(bank)
    error, action = _episode(bank, load_controller(out))
    # the criteria, applied to doing nothing: it misses by all of |a*| and keeps the offset
    assert torch.equal(zero_action, torch.zeros(2)) and zero_error > 0.4
    assert (zero_action - optimum).norm() > 0.25 * optimum.norm()
    # the learned policy: within 25 % of the optimal action, and most of the offset removed
    assert (action - optimum).norm() < 0.25 * optimum.norm(), (action, optimum)
    assert error < 0.3 * zero_error, (error, zero_error)
