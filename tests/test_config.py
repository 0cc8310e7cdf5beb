"""Profiles validate against the schema; bad keys and values are named."""

from __future__ import annotations

import dataclasses
import importlib

import pytest
import yaml

from windswarm.config import CONFIG_DIR, ConfigError, load_config, load_schema
from windswarm.wind.config import WindConfig


@pytest.mark.parametrize("profile", ["smoke", "default", "paper"])
def test_profiles_are_valid(profile):
    config = load_config(CONFIG_DIR / f"{profile}.yaml")
    assert config["profile"] == profile
    WindConfig(**{"seed": config["seed"], **config["wind"]})


SECTIONS = [
    ("wind", "windswarm.wind.config:WindConfig"),
    ("swarm", "windswarm.swarm.config:SwarmConfig"),
    ("train", "windswarm.training.sac:SACConfig"),
    ("evaluation", "windswarm.evaluation.protocol:EvalConfig"),
]


@pytest.mark.parametrize(("name", "target"), SECTIONS)
def test_schema_keys_and_defaults_equal_the_dataclass(name, target):
    module, cls_name = target.split(":")
    cls = getattr(importlib.import_module(module), cls_name)
    schema = load_schema()["properties"][name]
    assert schema["additionalProperties"] is False
    fields = {f.name: f for f in dataclasses.fields(cls)}
    assert set(schema["properties"]) == set(fields)
    for key, spec in schema["properties"].items():
        assert spec.get("type") and spec.get("description", "").strip(), key
        if key in ("seed", "device"):  # passed down from the profile's top level
            assert "default" not in spec, key
            continue
        field = fields[key]
        default = field.default_factory() if field.default is dataclasses.MISSING else field.default
        expected = list(default) if isinstance(default, tuple) else default
        if isinstance(expected, float):
            assert spec["default"] == pytest.approx(expected), key
        else:
            assert spec["default"] == expected, key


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


@pytest.mark.parametrize("text", ["", "# a profile to fill in\n\n# (nothing yet)\n", "{}\n"])
def test_an_empty_or_comment_only_profile_is_refused(tmp_path, text):
    # before: taken as the schema's defaults (the default profile's), with no warning
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=f"{path}: the profile is empty"):
        load_config(path)


def test_integer_keys_written_as_floats_are_refused_naming_each_key(tmp_path):
    # before: 9.0 passed the schema (JSON Schema counts it as an integer), then
    # range(9.0) failed naming no key, and evaluation.k 4.0 was recorded as "k 4.0"
    text = "swarm:\n  n: 9.0\n  episode_steps: 150.0\nevaluation:\n  k: 4.0\n"
    with pytest.raises(ConfigError) as err:
        load_config(_write(tmp_path, text))
    message = str(err.value)
    assert "swarm.n: 9.0 is a float where an integer is needed; write 9" in message
    assert "swarm.episode_steps: 150.0 is a float where an integer is needed" in message
    assert "evaluation.k: 4.0 is a float where an integer is needed; write 4" in message
    # a fraction is a plain type error; a number key still takes an integer
    with pytest.raises(ConfigError, match="swarm.n: 9.5 is not of type 'integer'"):
        load_config(_write(tmp_path, "swarm:\n  n: 9.5\n"))
    assert load_config(_write(tmp_path, "swarm:\n  dt: 1\n"))["swarm"]["dt"] == 1


def test_the_commands_refuse_a_float_integer_before_running(tmp_path, capsys):
    from windswarm.cli import main as cli

    profile = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())
    profile["evaluation"]["k"] = 4.0
    path = _write(tmp_path, yaml.safe_dump(profile))
    out = tmp_path / "tracking.nc"
    argv = ["evaluate", "--config", str(path), "--method", "tracking", "--out", str(out)]
    assert cli(argv) == 2 and not out.exists()
    assert "evaluation.k: 4.0 is a float where an integer is needed" in capsys.readouterr().err
