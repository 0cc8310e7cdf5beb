"""SwarmConfig: schema keys equal the fields; bad values are clear errors."""

from __future__ import annotations

import pytest

from windswarm.config import ConfigError, section, validate_config
from windswarm.swarm.config import NOISE_PRESETS, SwarmConfig


def test_profile_section_builds_the_dataclass():
    config = validate_config({"swarm": {"n": 36, "controller": "observer"}})
    cfg = section(config, "swarm", SwarmConfig)
    assert (cfg.n, cfg.side, cfg.controller, cfg.k) == (36, 6, "observer", 12)
    assert cfg.reward_weights == (1.0, 1.0, 10.0, 10.0)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("k", 0, r"swarm.k = 0: must be >= 1"),
        ("n", 24, r"swarm.n = 24: must be a perfect square"),
        ("controller", "pidd", r"swarm.controller = 'pidd': unknown, choose one of tracking"),
        ("target", "spiral", r"swarm.target = 'spiral': unknown"),
        ("pressure_model", "total", r"swarm.pressure_model = 'total': unknown"),
        ("substeps", 0, r"swarm.substeps = 0: must be >= 1"),
        ("dt", 0.0, r"swarm.dt = 0.0: must be > 0"),
        ("noise_velocity", -0.1, r"swarm.noise_velocity = -0.1: must be >= 0"),
        ("reward_weights", (1, 1, 10), r"need 4 weights"),
        ("observer_cutoff_hz", 0.0, r"observer_cutoff_hz = 0.0: must be > 0"),
    ],
)
def test_bad_value_is_a_clear_error(key, value, message):
    with pytest.raises(ValueError, match=message):
        SwarmConfig(**{key: value})


def test_profile_with_bad_value_names_the_key():
    with pytest.raises(ConfigError, match=r"swarm.k: 0 is less than the minimum of 1"):
        validate_config({"swarm": {"k": 0}})
    with pytest.raises(ConfigError, match=r"swarm.controller: 'pidd' does not match"):
        validate_config({"swarm": {"controller": "pidd"}})


def test_force_bound_is_the_drag_of_a_15_m_s_wind():
    # code-as-run: 0.02914 m s-2 per (m/s)^2 times 15^2, times the mass
    cfg = SwarmConfig()
    assert cfg.force_bound == pytest.approx(0.5 * 1.184 * 0.47 * 3.141592653589793e-2 * 225)
    assert cfg.force_bound / cfg.mass == pytest.approx(6.556, abs=1e-3)


def test_noise_presets():
    cfg = SwarmConfig().with_noise("code")
    assert (cfg.noise_position, cfg.noise_velocity, cfg.noise_pressure) == NOISE_PRESETS["code"]
    assert SwarmConfig().with_noise("paper") == SwarmConfig()
    with pytest.raises(ValueError, match="noise preset"):
        SwarmConfig().with_noise("loud")
