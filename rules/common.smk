# Configuration, paths and input functions shared by every stage.
import sys
from pathlib import Path

from windswarm.config import CONFIG_DIR, ConfigError, load_config, validate_config
from windswarm.wind.config import WindConfig

# The profile is config/default.yaml unless --configfile names another; it is validated
# against config/schema/ before any rule is planned, so a mistyped key stops here.
if config:
    PROFILE = (
        str(workflow.overwrite_configfiles[-1])
        if workflow.overwrite_configfiles
        else ""
    )
    config = validate_config(dict(config), source=PROFILE or "--config")
else:
    PROFILE = str(CONFIG_DIR.relative_to(Path.cwd()) / "default.yaml")
    config.update(load_config(PROFILE))
if not PROFILE:
    raise ConfigError("pass the profile with --configfile config/<profile>.yaml")

WIND = WindConfig(**{"seed": config["seed"], **config["wind"]})
WIND_DIR = config["wind_dir"]
RESULTS = config["results_dir"]
FIELD_IDS = [f"{i:03d}" for i in range(WIND.n_fields)]
TEST_IDS = [f"{i:03d}" for i in WIND.test_ids()]


wildcard_constraints:
    id=r"\d{3}",


TRAIN_IDS = [i for i in FIELD_IDS if i not in TEST_IDS]


def wind_files(ids=FIELD_IDS):
    return [f"{WIND_DIR}/wind_{i}.nc" for i in ids]


def verified_winds(ids):
    """Markers of fields verified against the recorded index (inputs of later stages)."""
    return [f"{RESULTS}/verified/wind_{i}.ok" for i in ids]


def get_final_output():
    return [
        f"{WIND_DIR}/index.csv",
        f"{RESULTS}/wind_verified.txt",
        "figures/re_evolution.pdf",
        "figures/wind_snapshots.pdf",
    ] + FINAL_OUTPUT_EXTRA


# later stages append their targets here
FINAL_OUTPUT_EXTRA = []
