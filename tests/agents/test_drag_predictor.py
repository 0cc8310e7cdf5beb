"""The drag predictor: what it is untrained, what the ablation can see, its edge inputs."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

from windswarm.agents.drag_predictor import (
    DragPredictor,
    DragPredictorController,
    PredictorArch,
    edge_features,
)
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import resolve_controller
from windswarm.swarm.env import SwarmEnv

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "swarm"))
from swarm_banks import varying_bank  # noqa: E402

torch.set_num_threads(1)


def _forces(controller, steps: int = 40) -> torch.Tensor:
    cfg = SwarmConfig(n=9, k=4, episode_steps=steps)
    env = SwarmEnv(cfg, varying_bank(), 2, seed=3)
    obs = env.reset()
    controller.reset(env)
    out = []
    for _ in range(steps):
        force = controller(obs)
        out.append(force)
        obs, _, _, _ = env.step(force)
    return torch.stack(out)


@pytest.mark.parametrize("neighbours", [True, False])
def test_untrained_predictor_is_the_extrapolating_observer(neighbours):
    # the head starts at zero: d_hat = f_hat + g (f_hat - f_hat_prev), the registered
    # extrapolating observer with the same gain, step for step in closed loop
    arch = PredictorArch(window=4, hidden=8, neighbours=neighbours, base_gain=0.7)
    learned = _forces(DragPredictorController(DragPredictor(arch)))
    classical = _forces(resolve_controller("extrapolating")(gain=0.7))
    assert learned.abs().max() > 1e-3  # the wind pushes: the forces are not all zero
    torch.testing.assert_close(learned, classical, rtol=1e-5, atol=1e-7)


def test_edge_features_hold_the_neighbours_window_relative_to_the_robots():
    history = torch.arange(2 * 3 * 3 * 2, dtype=torch.float32).reshape(2, 3, 3, 2)  # (B, n, W, 2)
    neighbors = torch.tensor([[[1, 2], [0, 2], [0, 1]]] * 2)  # (B, n, k)
    rel_pos = torch.randn(2, 3, 2, 2)
    x = edge_features(history, neighbors, rel_pos)  # (B, n, k, 2W + 2(W-1) + 2)
    assert x.shape == (2, 3, 2, 6 + 4 + 2)
    b, i, slot = 1, 2, 0  # robot 2's first neighbour is robot 0
    j = int(neighbors[b, i, slot])
    torch.testing.assert_close(x[b, i, slot, :6], (history[b, j] - history[b, i]).flatten())
    torch.testing.assert_close(
        x[b, i, slot, 6:10], (history[b, j, :-1] - history[b, j, 1:]).flatten()
    )
    torch.testing.assert_close(x[b, i, slot, 10:], rel_pos[b, i, slot])


def _inputs(seed: int):
    g = torch.Generator().manual_seed(seed)
    history = torch.randn(3, 9, 4, 2, generator=g)
    velocity = torch.randn(3, 9, 2, generator=g)
    neighbors = torch.stack([torch.randperm(9, generator=g)[:4] for _ in range(27)]).reshape(
        3, 9, 4
    )
    rel_pos = torch.randn(3, 9, 4, 2, generator=g)
    return history, velocity, neighbors, rel_pos


@pytest.mark.parametrize("neighbours", [True, False])
def test_only_the_cooperative_network_reads_the_neighbours(neighbours):
    torch.manual_seed(0)
    model = DragPredictor(PredictorArch(window=4, hidden=8, neighbours=neighbours))
    torch.nn.init.normal_(model.psi[-1].weight)  # a trained head: not the extrapolation
    history, velocity, neighbors, rel_pos = _inputs(0)
    before = model(history, velocity, neighbors, rel_pos)
    # other neighbours at other places, robot 0's own window and velocity unchanged
    _, _, neighbors2, rel_pos2 = _inputs(1)
    history2 = history.clone()
    history2[:, 1:] += 1.0
    after = model(history2, velocity, neighbors2, rel_pos2)
    if neighbours:
        assert (after[:, 0] - before[:, 0]).abs().max() > 1e-4
    else:
        torch.testing.assert_close(after[:, 0], before[:, 0])


def test_architecture_round_trips_through_its_checkpoint_dict():
    arch = PredictorArch(window=5, hidden=16, neighbours=False, base_gain=0.8)
    assert arch.as_dict()["name"] == "drag_predictor_noneigh"
    assert PredictorArch.from_dict(arch.as_dict()) == arch
    with pytest.raises(ValueError, match="not a drag-predictor"):
        PredictorArch.from_dict({"name": "full", "encoder": "gcnn"})
