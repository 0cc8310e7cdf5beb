"""Every profile builds an EvalConfig (schema keys: tests/test_config.py)."""

import pytest

from windswarm.config import CONFIG_DIR, load_config, section
from windswarm.evaluation.protocol import EvalConfig


@pytest.mark.parametrize("profile", ["smoke", "default", "paper"])
def test_profiles_build_an_eval_config(profile):
    config = load_config(CONFIG_DIR / f"{profile}.yaml")
    cfg = section(config, "evaluation", EvalConfig)
    assert cfg.seed == config["seed"] and cfg.split == "test"
