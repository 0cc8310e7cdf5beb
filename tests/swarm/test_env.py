"""SwarmEnv: the paper's state, reward and dynamics; seeding and batching."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from swarm_banks import uniform_bank, varying_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import DisturbanceObserver
from windswarm.swarm.dynamics import drag_force, euler_substep
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.graph import knn

QUIET = SwarmConfig(noise_position=0.0, noise_velocity=0.0, noise_pressure=0.0)


def _random_compensation(env: SwarmEnv, g: torch.Generator) -> torch.Tensor:
    shape = (env.num_envs, env.n, 2)
    return (2 * torch.rand(shape, generator=g, dtype=torch.float64) - 1) * env.force_bound


def test_zero_wind_tracking_only_holds_the_formation_exactly():
    env = SwarmEnv(dataclasses.replace(QUIET, episode_steps=300), uniform_bank(0, 0), 2, seed=1)
    obs = env.reset()
    start = env.position.clone()
    done = False
    while not done:
        obs, reward, done, info = env.step(torch.zeros(2, 25, 2))
        assert info["position_error"].max() == 0 and reward.abs().max() == 0
    assert torch.equal(env.position, start) and obs.features[..., :4].abs().max() == 0


def test_without_drag_tracking_follows_a_line_and_a_circle():
    # a moving robot feels the drag of still air, so switch the drag off (C_d = 0) to
    # check the tracking law and its feed-forward acceleration alone
    for target, tol in (("line", 1e-9), ("circle", 1e-3)):
        cfg = dataclasses.replace(QUIET, episode_steps=300, target=target, drag_coefficient=0.0)
        env = SwarmEnv(cfg, uniform_bank(0, 0), 2, seed=2)
        env.reset()
        start = env.position.clone()
        worst = 0.0
        for _ in range(cfg.episode_steps):
            _, _, _, info = env.step(torch.zeros(2, 25, 2))
            worst = max(worst, float(info["position_error"].max()))
        assert worst < tol, target
        assert (env.position - start).norm(dim=-1).min() > 1.0, target  # it did move


@pytest.mark.parametrize("prediction", ["paper", "substep"])
def test_e_is_the_integrated_effect_of_drag_and_compensation(prediction):
    # noise-free, drag held over the step: e_r = -(c_N dt^2 / m) (B_u u_tt + f_c + f_drag),
    # e_v = -(dt / m) (f_c + f_drag), with B_u = 1 for eq. sim and 0 for the substep prediction
    cfg = dataclasses.replace(QUIET, prediction=prediction)
    env = SwarmEnv(cfg, varying_bank(), 3, seed=3)
    env.reset()
    g = torch.Generator().manual_seed(0)
    N = cfg.substeps
    c = (N - 1) / (2 * N) * cfg.dt**2 / cfg.mass  # derived in windswarm.swarm.dynamics
    b_u = 1.0 if prediction == "paper" else 0.0
    for _ in range(20):
        drag = env.drag.clone()
        obs, _, _, info = env.step(_random_compensation(env, g))
        force = info["compensation"] + drag
        e = obs.features[..., :4].double()
        torch.testing.assert_close(
            e[..., :2], -c * (b_u * info["tracking"] + force), atol=1e-7, rtol=1e-5
        )
        torch.testing.assert_close(e[..., 2:], -(cfg.dt / cfg.mass) * force, atol=1e-7, rtol=1e-5)
        assert torch.equal(info["drag"], drag)


def test_substep_drag_matches_a_reference_integration():
    # drag re-sampled at every substep j: e_v = -(h/m)(N f_c + sum f_j),
    # e_r = -(h^2/m)(N (N-1)/2 (u_tt + f_c) + sum (N-1-j) f_j)
    cfg = dataclasses.replace(QUIET, drag_update="substep", substeps=4)
    winds = varying_bank()
    env = SwarmEnv(cfg, winds, 2, seed=4)
    env.reset()
    g = torch.Generator().manual_seed(1)
    N, h, m = cfg.substeps, cfg.dt / cfg.substeps, cfg.mass
    for step in range(5):
        r, v = env.position.clone(), env.velocity.clone()
        obs, _, _, info = env.step(_random_compensation(env, g))
        u = info["tracking"] + info["compensation"]
        f_sum, f_weighted = 0.0, 0.0
        for j in range(N):
            w = winds.sample(env.field_index, (step + j / N) * cfg.dt, r)[..., :2]
            f_j = drag_force(w - v, cfg.drag_factor)
            f_sum, f_weighted = f_sum + f_j, f_weighted + (N - 1 - j) * f_j
            r, v = euler_substep(r, v, (u + f_j) / m, h)
        torch.testing.assert_close(env.position, r, rtol=0, atol=1e-12)
        torch.testing.assert_close(info["drag"], f_sum / N)
        e = obs.features[..., :4].double()
        e_r = -(h**2 / m) * (N * (N - 1) / 2 * u + f_weighted)
        e_v = -(h / m) * (N * info["compensation"] + f_sum)
        torch.testing.assert_close(e[..., :2], e_r, atol=1e-7, rtol=1e-5)
        torch.testing.assert_close(e[..., 2:], e_v, atol=1e-7, rtol=1e-5)


@pytest.mark.parametrize("norm", ["l1", "l2"])
def test_reward_is_minus_the_weighted_norm_of_e(norm):
    cfg = SwarmConfig(reward_norm=norm).with_noise("code")
    env = SwarmEnv(cfg, varying_bank(), 2, seed=5)
    env.reset()
    beta = torch.tensor([1.0, 1.0, 10.0, 10.0])
    for _ in range(5):
        obs, reward, _, _ = env.step(torch.zeros(2, 25, 2))
        weighted = beta * obs.features[..., :4]
        expected = weighted.abs().sum(-1) if norm == "l1" else weighted.norm(dim=-1)
        assert reward.shape == (2, 25) and reward.dtype == torch.float32
        torch.testing.assert_close(reward, -expected)
        assert (reward < 0).all()


def _run(env: SwarmEnv, steps: int, fields=None) -> list[torch.Tensor]:
    """Features, rewards and true positions of ``steps`` observer-controlled steps."""
    controller = DisturbanceObserver(cutoff_hz=2.0)
    obs = env.reset(fields)
    controller.reset(env)
    out = [obs.features, env.field_index.clone()]
    for _ in range(steps):
        obs, reward, _, _ = env.step(controller(obs))
        out += [obs.features, reward, env.position.clone()]
    return out


def test_same_seed_gives_identical_trajectories():
    cfg = SwarmConfig(episode_steps=70).with_noise("code")
    a = _run(SwarmEnv(cfg, varying_bank(), 3, seed=11), 70)
    b = _run(SwarmEnv(cfg, varying_bank(), 3, seed=11), 70)
    c = _run(SwarmEnv(cfg, varying_bank(), 3, seed=12), 70)
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
    assert not torch.equal(a[-1], c[-1])


@pytest.mark.parametrize("target", ["station", "circle"])
def test_an_env_in_a_batch_equals_the_env_alone(target):
    # 70 steps cross a noise chunk (64 steps); a second episode redraws field and place
    cfg = SwarmConfig(episode_steps=70, target=target).with_noise("code")
    batch = SwarmEnv(cfg, varying_bank(), 4, seed=7)
    alone = SwarmEnv(cfg, varying_bank(), 1, seed=7, first_env=2)
    for _ in range(2):
        for x, y in zip(_run(batch, 70), _run(alone, 70), strict=True):
            assert torch.equal(x[2:3], y), "environment 2 differs between batch and alone"


def test_reset_with_fields_and_seed():
    cfg = dataclasses.replace(QUIET, episode_steps=5)
    fresh = SwarmEnv(cfg, varying_bank(fields=5), 3, seed=9)
    fresh.reset()
    env = SwarmEnv(cfg, varying_bank(fields=5), 3, seed=0)
    env.reset()
    env.reset(seed=9)  # reseeded: the episode that a fresh env with seed 9 starts with
    assert torch.equal(env.position, fresh.position)
    assert torch.equal(env.field_index, fresh.field_index)
    env.reset(fields=torch.tensor([4, 0, 2]))
    assert env.field_index.tolist() == [4, 0, 2]
    with pytest.raises(ValueError, match=r"fields must be 3 indices in \[0, 5\)"):
        env.reset(fields=torch.tensor([0, 1, 5]))


def test_clipping_and_the_previous_compensation_feature():
    cfg = dataclasses.replace(QUIET, state_prev_compensation=True)
    env = SwarmEnv(cfg, varying_bank(), 2, seed=0)
    obs = env.reset()
    assert env.obs_dim == 9 and obs.features.shape == (2, 25, 9)
    f = torch.full((2, 25, 2), 100.0)
    f[..., 1] = -0.5
    obs, _, _, info = env.step(f)
    assert torch.equal(
        info["compensation"][..., 0], torch.full((2, 25), env.force_bound, dtype=torch.float64)
    )
    assert torch.equal(info["compensation"][..., 1], torch.full((2, 25), -0.5, dtype=torch.float64))
    assert torch.equal(obs.features[..., 7:], info["compensation"].float())


@pytest.mark.parametrize("model", ["static", "dynamic"])
def test_pressure_models(model):
    cfg = dataclasses.replace(QUIET, pressure_model=model)
    env = SwarmEnv(cfg, uniform_bank(3.0, 4.0, p=7.0), 1, seed=0)
    obs = env.reset()  # robots at rest: the relative wind is the wind, |w| = 5 m/s
    expected = 7.0 if model == "static" else 0.5 * 1.184 * 25.0
    torch.testing.assert_close(obs.features[..., 6], torch.full((1, 25), expected))


def test_observation_graph_and_shapes():
    env = SwarmEnv(SwarmConfig(k=30).with_noise("code"), varying_bank(), 2, seed=0)
    obs = env.reset()
    assert env.k == 24 and obs.neighbors.shape == (2, 25, 24)
    neighbors, rel_pos = knn(obs.positions, 24)
    assert torch.equal(obs.neighbors, neighbors) and torch.equal(obs.rel_pos, rel_pos)
    assert obs.features.dtype == obs.positions.dtype == obs.rel_pos.dtype == torch.float32


def test_misuse_is_a_clear_error():
    env = SwarmEnv(dataclasses.replace(QUIET, episode_steps=2), varying_bank(), 2, seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(torch.zeros(2, 25, 2))
    env.reset()
    with pytest.raises(ValueError, match=r"compensation must have shape \(2, 25, 2\)"):
        env.step(torch.zeros(2, 25))
    env.step(torch.zeros(2, 25, 2))
    assert env.step(torch.zeros(2, 25, 2))[2] is True
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(torch.zeros(2, 25, 2))
    with pytest.raises(ValueError, match="does not cover an episode"):
        SwarmEnv(dataclasses.replace(QUIET, episode_steps=1000), varying_bank(), 1, seed=0)
    with pytest.raises(ValueError, match="does not fit in the 10 x 10 m domain"):
        SwarmEnv(dataclasses.replace(QUIET, n=196), varying_bank(), 1, seed=0)


@pytest.mark.parametrize("drag_update", ["step", "substep"])
def test_nan_in_a_wind_field_is_named_with_its_file_and_frame(drag_update):
    good = varying_bank(fields=3)
    data = good.data.clone()
    data[2, 7, 1] = float("nan")  # field id 42, frame 7 (t = 7 s), v
    bank = type(good)(data, good.t0, good.dt, good.lx, good.ly, ids=[40, 41, 42])
    cfg = dataclasses.replace(QUIET, n=4, k=3, episode_steps=300, drag_update=drag_update)
    env = SwarmEnv(cfg, bank, 1, seed=0)
    env.reset(fields=torch.tensor([2]))
    with pytest.raises(FloatingPointError) as err:
        for _ in range(300):
            env.step(torch.zeros(1, 4, 2, dtype=torch.float64))
    message = str(err.value)
    assert "wind field id 42 (file wind_042.nc), frame 7 (t = 7 s)" in message, message
    assert message.startswith("non-finite wind: v sampled at t = "), message
    assert env.time >= 6.0  # only samples that touch frame 7 (t in [6, 8] s) are NaN


def test_nan_compensation_is_blamed_on_the_controller_not_the_wind():
    env = SwarmEnv(dataclasses.replace(QUIET, n=4, k=3), varying_bank(), 2, seed=0)
    env.reset()
    force = torch.zeros(2, 4, 2, dtype=torch.float64)
    force[1, 3, 0] = float("nan")
    with pytest.raises(FloatingPointError, match=r"compensation force has 1 non-finite value\(s\), "
                       r"first at environment 1, robot 3: the controller made them"):  # fmt: skip
        env.step(force)


def test_reward_scale_multiplies_the_reward():
    base = SwarmConfig(reward_norm="l2").with_noise("code")
    runs = []
    for scale in (1.0, 1000.0):
        env = SwarmEnv(dataclasses.replace(base, reward_scale=scale), varying_bank(), 2, seed=5)
        env.reset()
        runs.append([env.step(torch.zeros(2, 25, 2))[1] for _ in range(3)])
    for one, scaled in zip(*runs, strict=True):
        torch.testing.assert_close(scaled, 1000.0 * one, rtol=1e-6, atol=0)


def test_x_sim_from_the_true_state_leaves_only_the_present_noise_in_calm_air():
    # calm air, no compensation and the substep prediction: x_sim from the previous true state
    # is the present true state exactly, so e = true - measured = minus this step's noise;
    # from the previous measured state e carries last step's noise too (about sqrt(2) larger)
    noisy = dataclasses.replace(SwarmConfig(prediction="substep"), noise_position=0.01)
    noisy = dataclasses.replace(noisy, noise_velocity=0.02)
    stds = {}
    for state in ("true_state", "measured"):
        cfg = dataclasses.replace(noisy, prediction_state=state)
        env = SwarmEnv(cfg, uniform_bank(0, 0), 4, seed=3)
        env.reset()
        es = []
        for _ in range(20):
            obs, _, _, _ = env.step(torch.zeros(4, 25, 2))
            e = obs.features[..., :4].double()
            if state == "true_state":
                true = torch.cat([env.position, env.velocity], dim=-1)
                measured = torch.from_numpy(env._measured[:4].transpose(1, 2, 0))  # (4, E, n)
                torch.testing.assert_close(e, true - measured, atol=1e-6, rtol=0)
            es.append(e)
        stds[state] = torch.stack(es).std(dim=(0, 1, 2))
    torch.testing.assert_close(stds["true_state"][:2], torch.full((2,), 0.01, dtype=torch.float64),
                               rtol=0.1, atol=0)  # fmt: skip
    assert (stds["measured"][:2] > 1.2 * stds["true_state"][:2]).all()


def test_step_info_is_a_mapping_made_on_first_access():
    env = SwarmEnv(SwarmConfig(), uniform_bank(2.0, -1.0), 3, seed=0)
    env.reset()
    drag_before = env.drag  # what the step holds (drag_update="step")
    _, _, _, info = env.step(torch.zeros(3, 25, 2))
    assert set(info) == {"tracking", "compensation", "drag", "position_error"} and len(info) == 4
    assert info["drag"] is info["drag"]  # made once, then kept
    torch.testing.assert_close(info["drag"], drag_before, rtol=0, atol=0)
    assert info["position_error"].shape == (3, 25)
    with pytest.raises(KeyError):
        info["wind"]
