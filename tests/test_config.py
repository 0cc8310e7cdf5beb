"""Profiles validate against the schema; bad keys and values are named."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from windswarm.config import CONFIG_DIR, ConfigError, load_config, load_schema
from windswarm.wind.config import WindConfig


@pytest.mark.parametrize("profile", ["smoke", "default", "paper"])
def test_profiles_are_valid(profile):
    config = load_config(CONFIG_DIR / f"{profile}.yaml")
    assert config["profile"] == profile
    WindConfig(**{"seed": config["seed"], **config["wind"]})


def test_schema_keys_equal_the_dataclass_fields():
    schema = load_schema()
    wind_keys = set(schema["properties"]["wind"]["properties"])
    assert wind_keys == {f.name for f in dataclasses.fields(WindConfig)}
    for key, spec in schema["properties"]["wind"]["properties"].items():
        assert spec.get("description"), key
        if key != "seed":
            default = getattr(WindConfig, key)
            assert spec["default"] == pytest.approx(default), key


def _write(tmp_path, text):
    path = tmp_path / "profile.yaml"
    path.write_text(text)
    return path


def test_unknown_key_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown key\(s\) wind.n_feilds"):
        load_config(_write(tmp_path, "wind:\n  n_feilds: 3\n"))
    with pytest.raises(ConfigError, match=r"unknown key\(s\) sede"):
        load_config(_write(tmp_path, "sede: 3\n"))


def test_mistyped_value_is_named(tmp_path):
    with pytest.raises(ConfigError, match="wind.sim_grid: 'big' is not of type 'integer'"):
        load_config(_write(tmp_path, "wind:\n  sim_grid: big\n"))


def test_inconsistent_values_are_named():
    with pytest.raises(ConfigError, match="wind.store_grid"):
        WindConfig(sim_grid=32, store_grid=64)


def test_defaults_are_filled(tmp_path):
    config = load_config(_write(tmp_path, yaml.safe_dump({"wind": {"n_fields": 4}})))
    assert config["wind"]["n_fields"] == 4
    assert config["wind"]["sim_grid"] == WindConfig.sim_grid
