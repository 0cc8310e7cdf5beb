"""The ``evaluation`` schema fragment against EvalConfig, and the profiles."""

import dataclasses

import pytest
import yaml

from windswarm.config import CONFIG_DIR, SCHEMA_DIR, load_config, section
from windswarm.evaluation.protocol import EvalConfig


def test_evaluation_schema_keys_and_defaults_equal_the_dataclass():
    schema = yaml.safe_load((SCHEMA_DIR / "evaluation.yaml").read_text())
    assert schema["additionalProperties"] is False
    fields = {f.name: f for f in dataclasses.fields(EvalConfig)}
    assert set(schema["properties"]) == set(fields)
    for name, prop in schema["properties"].items():
        assert prop["description"].strip(), name
        if name in ("seed", "device"):  # passed down from the profile's top level
            assert "default" not in prop
            continue
        default = getattr(EvalConfig(), name)
        assert prop["default"] == (list(default) if isinstance(default, tuple) else default), name


@pytest.mark.parametrize("profile", ["smoke", "default", "paper"])
def test_profiles_build_an_eval_config(profile):
    config = load_config(CONFIG_DIR / f"{profile}.yaml")
    cfg = section(config, "evaluation", EvalConfig)
    assert cfg.seed == config["seed"] and cfg.split == "test"
