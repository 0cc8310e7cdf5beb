"""Classical compensation controllers."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from swarm_banks import uniform_bank, varying_bank

from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import (
    DisturbanceObserver,
    IntegralController,
    Oracle,
    TrackingOnly,
    make_controller,
)
from windswarm.swarm.env import SwarmEnv

QUIET = SwarmConfig(noise_position=0.0, noise_velocity=0.0, noise_pressure=0.0, episode_steps=300)


def _errors(env: SwarmEnv, controller, steps: int | None = None) -> torch.Tensor:
    """True position error (m) after each step, shape (steps, E, n)."""
    obs = env.reset()
    controller.reset(env)
    out = []
    for _ in range(steps or env.cfg.episode_steps):
        obs, _, _, info = env.step(controller(obs))
        out.append(info["position_error"])
    return torch.stack(out)


def test_noise_free_oracle_keeps_the_position_error_below_1e_6_m():
    env = SwarmEnv(QUIET, varying_bank(), 3, seed=0)
    err = _errors(env, Oracle())
    assert float(err.max()) < 1e-6
    assert float(_errors(env, TrackingOnly()).max()) > 1e-2  # the wind does push


def test_observer_estimates_last_steps_drag():
    # noise-free in a uniform wind: f_hat[t] is the drag of step t - 1 exactly
    env = SwarmEnv(QUIET, uniform_bank(4.0, 3.0), 2, seed=1)
    obs = env.reset()
    observer = DisturbanceObserver()
    observer.reset(env)
    assert observer(obs).abs().max() == 0  # no previous step yet
    for _ in range(3):
        drag = env.drag.clone()
        obs, _, _, _ = env.step(observer.previous)
        torch.testing.assert_close(observer(obs).double(), -drag, atol=1e-5, rtol=1e-5)


def test_observer_and_integral_beat_tracking_only_in_a_steady_wind():
    env = SwarmEnv(QUIET, uniform_bank(4.0, 3.0), 2, seed=2)
    tracking = _errors(env, TrackingOnly())[-1].mean()
    # steady state of the PD alone: |f| / (m Kp) = 0.22 N / 0.6 N/m
    assert abs(float(tracking) - env.drag.norm(dim=-1).mean() / 0.6) < 0.02
    assert _errors(env, DisturbanceObserver())[-1].max() < 1e-3 * tracking
    assert _errors(env, IntegralController(gain=1.0))[-1].max() < 1e-3 * tracking


def test_low_pass_filter_reduces_the_noise_of_the_observer():
    cfg = SwarmConfig(episode_steps=200).with_noise("code")
    env = SwarmEnv(cfg, uniform_bank(4.0, 3.0), 4, seed=3)
    spread = {}
    for cutoff in (None, 0.5):
        observer = DisturbanceObserver(cutoff)
        obs = env.reset(seed=3)
        observer.reset(env)
        forces = []
        for _ in range(cfg.episode_steps):
            forces.append(observer(obs) + env.drag.float())  # compensation error, N
            obs, _, _, _ = env.step(forces[-1] - env.drag.float())
        spread[cutoff] = torch.stack(forces[50:]).std()
    assert spread[0.5] < 0.5 * spread[None]


def test_compensation_stays_within_the_bound():
    # a 30 m/s wind drags with 4 times the bound
    env = SwarmEnv(QUIET, uniform_bank(30.0, 0.0), 1, seed=4)
    for name in ("observer", "integral", "oracle"):
        controller = make_controller(dataclasses.replace(QUIET, controller=name))
        obs = env.reset()
        controller.reset(env)
        for _ in range(30):
            f = controller(obs)
            assert f.abs().max() <= env.force_bound * (1 + 1e-6), name
            obs, _, _, _ = env.step(f)
    torch.testing.assert_close(
        f[..., 0].double(), torch.full((1, 25), -env.force_bound, dtype=torch.float64)
    )


# ---- the registry: built-ins and controllers of your own by import path

PLUGIN = '''
import torch
from windswarm.swarm.controllers import CompensationController


class Damped(CompensationController):
    """A controller defined outside the package (halves a constant push)."""

    learned = False

    def __call__(self, obs):
        return torch.full_like(obs.positions, -0.1)


class Trained(CompensationController):
    name, label, learned = "my_policy", "My policy", True

    def __call__(self, obs):
        return torch.zeros_like(obs.positions)


NOT_A_CONTROLLER = 3
'''


def _schema_names():
    import re

    import yaml

    from windswarm.config import SCHEMA_DIR

    swarm = yaml.safe_load((SCHEMA_DIR / "swarm.yaml").read_text())
    pattern = swarm["properties"]["controller"]["pattern"]
    names = re.match(r"\^\(([a-z_|]+)\|", pattern).group(1).split("|")
    evaluation = yaml.safe_load((SCHEMA_DIR / "evaluation.yaml").read_text())
    return names, evaluation["properties"]["classical"]["items"]["enum"]


def test_builtins_are_registered_and_the_schema_lists_exactly_them():
    from windswarm.swarm.controllers import CONTROLLERS

    package = ("windswarm.swarm.controllers", "windswarm.swarm.estimators")
    builtins = [n for n, c in CONTROLLERS.items() if c.__module__ in package]
    assert builtins[:4] == ["tracking", "observer", "integral", "oracle"]
    estimators = ["residual", "decoded_tracking", "extrapolating", "lowpass_observer"]
    assert builtins[4:] == [*estimators, "fused_observer"]
    swarm_names, classical = _schema_names()
    # a built-in registered with @register_controller must be added to both schema lists
    assert swarm_names == builtins and classical == builtins
    assert not any(cls.learned for cls in CONTROLLERS.values())
    assert make_controller(dataclasses.replace(QUIET, controller="observer")).label == (
        "Disturbance observer"
    )


def test_a_controller_of_your_own_by_file_or_module_path(tmp_path, monkeypatch):
    from windswarm.config import validate_config
    from windswarm.swarm.controllers import resolve_controller

    (tmp_path / "my_controllers.py").write_text(PLUGIN)
    by_file = resolve_controller(f"{tmp_path}/my_controllers.py:Damped")
    assert by_file.name == "Damped" and by_file.learned is False  # name defaults to the class
    monkeypatch.syspath_prepend(str(tmp_path))
    trained = resolve_controller("my_controllers:Trained")
    assert (trained.name, trained.label, trained.learned) == ("my_policy", "My policy", True)

    # a profile may name it; the controller then runs in the simulator
    config = validate_config({"swarm": {"controller": "my_controllers:Damped"}})
    cfg = dataclasses.replace(QUIET, controller=config["swarm"]["controller"])
    controller = make_controller(cfg)
    env = SwarmEnv(cfg, uniform_bank(4.0, 3.0), 1, seed=0)
    obs = env.reset()
    controller.reset(env)
    assert float(controller(obs).min()) == pytest.approx(-0.1)


def test_bad_controller_specs_are_named(tmp_path, monkeypatch):
    from windswarm.swarm.controllers import register_controller, resolve_controller

    (tmp_path / "my_controllers.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    cases = {
        "pid": "'pid': unknown, choose one of tracking, observer, integral, oracle",
        "no_such_module:X": "cannot import module 'no_such_module'",
        "my_controllers:Missing": "my_controllers has no attribute 'Missing'",
        "my_controllers:NOT_A_CONTROLLER": "is not a CompensationController subclass",
        f"{tmp_path}/absent.py:X": "absent.py not found",
    }
    for spec, message in cases.items():
        with pytest.raises(ValueError, match=message):
            resolve_controller(spec, "--method")
    with pytest.raises(ValueError, match="swarm.controller = 'pid': unknown"):
        SwarmConfig(controller="pid")

    class Clash(TrackingOnly):
        name = "observer"

    with pytest.raises(ValueError, match="'observer' is taken"):
        register_controller(Clash)
