"""Generators live on the device of the tensors they fill (the GPU path, checked on CPU).

No GPU here: the device logic is checked with the ``meta`` device, which every sampling
function treats as a non-CPU device, and with a ``cuda`` device name (no GPU is needed to
name one). A CPU generator handed to a draw on another device must fail with the named
:class:`GeneratorDeviceError` before torch's own "Expected a 'cuda' device type".
"""

import pytest
import torch

from windswarm.agents.registry import architecture, build_actor
from windswarm.swarm.rng import GeneratorDeviceError, check_generator, make_generator
from windswarm.training.buffer import ReplayBuffer


def test_make_generator_builds_on_the_named_device_and_seeds_it():
    g = make_generator(3, "cpu")
    assert g.device.type == "cpu"
    assert torch.equal(torch.rand(4, generator=g), torch.rand(4, generator=make_generator(3)))
    with pytest.raises(GeneratorDeviceError, match="meta"):
        make_generator(0, "meta")


@pytest.mark.parametrize("device", ["meta", "cuda", "cuda:1"])
def test_check_generator_refuses_a_generator_of_another_device(device):
    with pytest.raises(GeneratorDeviceError, match=r"the draw: the generator is on cpu"):
        check_generator(make_generator(0), device, "the draw")
    check_generator(None, device, "the draw")  # torch's default generator of that device
    check_generator(make_generator(0), "cpu", "the draw")


def test_policy_sampling_draws_on_the_networks_device():
    actor = build_actor(architecture("full", 7)).to("meta")
    obs = torch.empty(2, 4, 7, device="meta")
    from windswarm.agents.gcnn import make_graph

    graph = make_graph(
        torch.zeros(2, 4, 3, dtype=torch.long, device="meta"),
        4,
        rel_sum=torch.empty(2, 4, 2, device="meta"),
    )
    with pytest.raises(GeneratorDeviceError, match="Actor.get_action"):
        actor.get_action(obs, graph, make_generator(0))
    action, log_pi, _ = actor.get_action(obs, graph, None)  # drawn on the tensors' device
    assert action.device.type == "meta" and log_pi.shape == (2, 4)


def test_replay_sampling_draws_indices_on_the_buffers_device():
    rb = ReplayBuffer(8, 4, 3, 7, device="meta")
    with pytest.raises(GeneratorDeviceError, match="ReplayBuffer.sample"):
        rb.sample(2, make_generator(0))
    cpu = ReplayBuffer(8, 4, 3, 7)
    cpu.add(
        **{
            key: torch.zeros(2, *value.shape[1:], dtype=value.dtype)
            for key, value in cpu.data.items()
        }
    )
    assert cpu.sample(3, make_generator(0)).obs.shape == (3, 4, 7)
