"""SwarmTorchRLEnv: TorchRL's spec check, the simulator's numbers, lockstep resets, seeding."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest
import torch

pytest.importorskip("torchrl")

from swarm_small import SMALL_SWARM  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

from windswarm.config import PROJECT_ROOT  # noqa: E402
from windswarm.interfaces import SwarmTorchRLEnv  # noqa: E402
from windswarm.swarm.env import SwarmEnv  # noqa: E402

# one variant per switch of SwarmConfig that changes what the environment computes
SWITCHES = [
    {},
    {"drag_update": "substep", "substeps": 4},
    {"pressure_model": "dynamic"},
    {"prediction": "substep"},
    {"state_prev_compensation": True},
    {"reward_norm": "l2", "reward_weights": (1.0, 2.0, 5.0, 5.0)},
    {"target": "circle", "target_radius": 1.0},
    {"target": "line", "noise_position": 0.1, "noise_velocity": 0.1, "noise_pressure": 1.0},
    {"k": 20},  # k >= n - 1: every other robot
]


@pytest.mark.parametrize("switch", SWITCHES, ids=lambda s: ",".join(s) or "default")
def test_check_env_specs_passes_for_every_switch(train_winds, switch):
    cfg = dataclasses.replace(SMALL_SWARM, episode_steps=4, **switch)
    env = SwarmTorchRLEnv(cfg, train_winds, num_envs=3, seed=0)
    check_env_specs(env, break_when_any_done="both")  # rollouts of 3 steps cross an episode end
    td = env.rollout(9, break_when_any_done=False)
    assert td.batch_size == (3, 9)
    assert td["robots", "observation"].shape == (3, 9, 9, 9 if cfg.state_prev_compensation else 7)
    assert td["robots", "neighbors"].shape[-1] == min(cfg.k, 8)


@pytest.mark.parametrize("graph,privileged", [(False, False), (True, False), (False, True)])
def test_check_env_specs_without_graph_or_privileged_keys(train_winds, graph, privileged):
    env = SwarmTorchRLEnv(SMALL_SWARM, train_winds, 2, graph=graph, privileged=privileged)
    check_env_specs(env)
    keys = env.observation_spec["robots"].keys()
    assert ("neighbors" in keys) == graph and ("info" in keys) == privileged


def test_specs_are_the_papers_state_bound_and_reward(train_winds):
    env = SwarmTorchRLEnv(SMALL_SWARM, train_winds, num_envs=2)
    action = env.action_spec["robots", "action"]
    assert action.shape == (2, 9, 2)
    assert torch.allclose(action.space.high, torch.tensor(SMALL_SWARM.force_bound))
    assert torch.allclose(action.space.low, torch.tensor(-SMALL_SWARM.force_bound))
    assert env.observation_spec["robots", "observation"].shape == (2, 9, 7)
    assert env.reward_spec["robots", "reward"].shape == (2, 9, 1)
    assert env.done_spec["truncated"].shape == (2, 1)
    # a random policy's rewards are -||beta (.) e||_1 <= 0 and its actions within the bound
    td = env.rollout(5)
    assert (td["next", "robots", "reward"] <= 0).all()
    assert td["robots", "action"].abs().max() <= SMALL_SWARM.force_bound


def test_steps_are_the_simulators_own_and_end_by_truncation(train_winds):
    # the wrapper adds nothing: same seed and forces give SwarmEnv's numbers bit for bit
    env = SwarmTorchRLEnv(SMALL_SWARM, train_winds, num_envs=2, seed=5)
    ref = SwarmEnv(SMALL_SWARM, train_winds, 2, seed=5)
    td, obs = env.reset(), ref.reset()
    assert torch.equal(td["robots", "observation"], obs.features)
    g = torch.Generator().manual_seed(0)
    for t in range(SMALL_SWARM.episode_steps):
        force = (torch.rand(2, 9, 2, generator=g) * 2 - 1) * env.force_bound
        td.set(("robots", "action"), force)
        td = env.step(td)
        obs, reward, done, info = ref.step(force)
        nxt = td["next"]
        assert torch.equal(nxt["robots", "observation"], obs.features)
        assert torch.equal(nxt["robots", "reward"][..., 0], reward)
        assert torch.equal(nxt["robots", "neighbors"], obs.neighbors)
        assert torch.equal(nxt["robots", "rel_pos"], obs.rel_pos)
        assert torch.equal(
            nxt["robots", "info", "position_error"][..., 0], info["position_error"].float()
        )
        assert bool(nxt["truncated"].all()) == done == (t == SMALL_SWARM.episode_steps - 1)
        assert not nxt["terminated"].any() and torch.equal(nxt["done"], nxt["truncated"])
        td = td["next"]


def test_partial_reset_is_refused_and_seeds_repeat_episodes(train_winds):
    env = SwarmTorchRLEnv(SMALL_SWARM, train_winds, num_envs=2)
    env.reset()
    from tensordict import TensorDict

    mask = TensorDict({"_reset": torch.tensor([[True], [False]])}, batch_size=[2])
    with pytest.raises(RuntimeError, match="lockstep"):
        env.reset(mask)
    env.set_seed(11)
    first = env.reset()["robots", "observation"]
    env.rollout(3)  # whatever ran in between
    env.set_seed(11)
    assert torch.equal(env.reset()["robots", "observation"], first)
    env.set_seed(12)
    assert not torch.equal(env.reset()["robots", "observation"], first)
    env.fix_fields(torch.tensor([1, 0]))
    assert env.reset()["field_index"].tolist() == [1, 0]


def test_from_profile_reaches_every_swarm_setting(small_wind_dir):
    env = SwarmTorchRLEnv.from_profile(
        PROJECT_ROOT / "config" / "smoke.yaml", data_dir=small_wind_dir, num_envs=2,
        episode_steps=30, state_prev_compensation=True, reward_norm="l2",
    )  # fmt: skip
    assert env.cfg.n == 9 and env.cfg.reward_norm == "l2" and env.obs_dim == 9
    check_env_specs(env)
    with pytest.raises(TypeError, match="no_such_switch"):
        SwarmTorchRLEnv.from_profile(
            PROJECT_ROOT / "config" / "smoke.yaml", data_dir=small_wind_dir, no_such_switch=1
        )


def test_windswarm_imports_without_the_rl_libraries():
    # with torchrl and pettingzoo unimportable, the core package and the interfaces module
    # import, and asking for an adapter names the pip command
    code = (
        "import sys; sys.modules['torchrl'] = None; sys.modules['pettingzoo'] = None\n"
        "import windswarm, windswarm.swarm, windswarm.interfaces as i\n"
        "for name in ('SwarmTorchRLEnv', 'SwarmParallelEnv'):\n"
        "    try:\n"
        "        getattr(i, name)\n"
        "    except ImportError as e:\n"
        "        assert 'pip install torchrl' in str(e), e\n"
        "    else:\n"
        "        raise SystemExit(name + ' imported without its library')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


@pytest.mark.filterwarnings("ignore:Creating .*WeightUpdater:DeprecationWarning")  # torchrl's own
def test_torchrl_collector_runs_across_episode_ends(train_winds):
    # TorchRL's own collector resets the teams together when their episodes end
    from torchrl.collectors import Collector
    from torchrl.envs.utils import RandomPolicy

    cfg = dataclasses.replace(SMALL_SWARM, episode_steps=5)
    env = SwarmTorchRLEnv(cfg, train_winds, num_envs=2)
    collector = Collector(
        env, RandomPolicy(env.full_action_spec), frames_per_batch=12, total_frames=36
    )
    dones = torch.cat([batch["next", "done"][..., 0] for batch in collector], dim=1)
    collector.shutdown()
    assert dones.shape == (2, 18)
    assert dones[0].nonzero().flatten().tolist() == [4, 9, 14]  # every 5th step, both teams
    assert torch.equal(dones[0], dones[1])
