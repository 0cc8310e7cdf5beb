"""SwarmParallelEnv: PettingZoo's API test, time-limit truncation, the simulator's numbers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402
from swarm_small import SMALL_SWARM  # noqa: E402

from windswarm.interfaces import SwarmParallelEnv  # noqa: E402
from windswarm.swarm.env import SwarmEnv  # noqa: E402


@pytest.mark.parametrize("graph", [False, True])
def test_parallel_api_test_passes(train_winds, graph):
    cfg = dataclasses.replace(SMALL_SWARM, episode_steps=40)
    env = SwarmParallelEnv(cfg, train_winds, seed=0, graph=graph)
    parallel_api_test(env, num_cycles=100)  # crosses two episode ends
    assert env.possible_agents == [f"robot_{i}" for i in range(9)]


def test_episode_ends_by_truncation_and_matches_the_simulator(train_winds):
    env = SwarmParallelEnv(SMALL_SWARM, train_winds, seed=3)
    ref = SwarmEnv(SMALL_SWARM, train_winds, 1, seed=3)
    obs, infos = env.reset(seed=4, options={"field": 1})
    ref_obs = ref.reset(fields=torch.tensor([1]), seed=4)
    assert np.array_equal(obs["robot_2"], ref_obs.features[0, 2].numpy())
    rng = np.random.default_rng(0)
    for t in range(SMALL_SWARM.episode_steps):
        force = rng.uniform(-env.force_bound, env.force_bound, (9, 2)).astype(np.float32)
        obs, rewards, terms, truncs, infos = env.step({f"robot_{i}": force[i] for i in range(9)})
        ref_obs, reward, done, info = ref.step(torch.from_numpy(force).double()[None])
        assert rewards["robot_5"] == float(reward[0, 5])
        assert infos["robot_0"]["position_error"] == float(info["position_error"][0, 0])
        assert not any(terms.values())
        assert all(truncs.values()) == done == (t == SMALL_SWARM.episode_steps - 1)
    assert env.agents == [] and env.state().shape == (9 * 7,)
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step({})


def test_reset_seed_repeats_the_episode_and_missing_actions_are_named(train_winds):
    env = SwarmParallelEnv(SMALL_SWARM, train_winds, graph=True)
    a, _ = env.reset(seed=7)
    zero = {agent: np.zeros(2, np.float32) for agent in env.agents}
    first = env.step(zero)[0]["robot_4"]["observation"]
    b, _ = env.reset(seed=7)
    assert np.array_equal(a["robot_4"]["rel_pos"], b["robot_4"]["rel_pos"])
    assert np.array_equal(env.step(zero)[0]["robot_4"]["observation"], first)
    with pytest.raises(KeyError, match="robot_3"):
        env.step({k: v for k, v in zero.items() if k != "robot_3"})
