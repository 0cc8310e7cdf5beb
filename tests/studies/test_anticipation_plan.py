"""The drag predictor study's plan (what rules/anticipation.smk runs): the shipped
checkpoints' settings, the training flags, the records of a level, and a light import."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import asdict, replace

import pytest

from windswarm.agents.drag_predictor import NAMES
from windswarm.config import PROJECT_ROOT
from windswarm.evaluation.table import PREDICTORS
from windswarm.studies import drag_predictor as study
from windswarm.training.drag_predictor import Args, parse_args

# the run's own paths and threads, which do not change the weights
PLUMBING = ("config", "out", "data", "num_threads")


def test_the_names_are_the_networks_and_the_tables():
    assert study.LEARNED == (NAMES[True], NAMES[False]) == PREDICTORS


@pytest.mark.parametrize("name", study.LEARNED)
def test_the_workflow_trains_with_the_settings_of_the_shipped_checkpoints(name):
    sidecars = sorted((PROJECT_ROOT / "checkpoints" / name).glob("seed*.json"))
    assert [p.stem for p in sidecars] == ["seed0", "seed1", "seed2"]
    for sidecar in sidecars:
        shipped = json.loads(sidecar.read_text())["train"]
        seed = int(sidecar.stem.removeprefix("seed"))
        # what the rule's command line parses to, with this checkpoint's seed
        flags = [*study.training_flags(name), "--seed", str(seed)]
        ours = asdict(parse_args(flags))
        assert {k: v for k, v in ours.items() if k not in PLUMBING} == {
            k: v for k, v in shipped.items() if k not in PLUMBING
        }, sidecar
    # the settings differ from the defaults, so the flags are needed (and a default change
    # to Args would be caught above)
    defaults = asdict(Args())
    assert all(defaults[k] != v for k, v in study.TRAIN_SETTINGS.items())


def test_the_flags_switch_the_neighbours_and_refuse_another_name():
    assert parse_args(study.training_flags("drag_predictor")).neighbours is True
    assert parse_args(study.training_flags("drag_predictor_noneigh")).neighbours is False
    with pytest.raises(ValueError, match="not a drag predictor"):
        study.training_flags("full")


def test_a_level_records_the_classical_trio_once_and_each_predictor_per_seed(tmp_path):
    runs = study.runs([0, 2])
    assert runs[:3] == [("observer", 0), ("extrapolating", 0), ("oracle", 0)]
    assert runs[3:] == [(n, s) for n in study.LEARNED for s in (0, 2)]
    paths = [study.record_path(tmp_path, "mid", n, s) for n, s in runs]
    assert len(set(paths)) == len(runs)
    assert paths[-1] == tmp_path / "mid" / "drag_predictor_noneigh_seed2.nc"
    # the names the evaluation writes are these: _controllers follows runs()
    factories = study._controllers(tmp_path, [0, 2])
    assert [(name, seed) for name, seed, _, _ in factories] == runs


def test_the_label_names_the_constants():
    label = study.predictor_label("Cooperative drag predictor", 4, 32, 1.0)
    assert (
        label
        == "Cooperative drag predictor (window 4, hidden 32, gain 1; epoch chosen on validation)"
    )


def test_the_workflow_imports_the_plan_without_torch():
    code = "import sys, windswarm.studies.drag_predictor; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_collected_data_is_what_the_workflow_trainings_read(small_wind_dir, tmp_path):
    import torch
    import yaml

    from windswarm.config import load_config
    from windswarm.training.drag_predictor import make_data

    profile = tmp_path / "tiny.yaml"
    swarm = {"n": 4, "k": 3, "episode_steps": 20}  # 5 recorded steps after the 15 skipped
    tiny = {"profile": "tiny", "seed": 0, "wind_dir": str(small_wind_dir), "swarm": swarm}
    profile.write_text(yaml.safe_dump({**tiny, "train": {"val_fields": 1}}))
    data = tmp_path / "data.pt"
    assert study.collect_data(str(profile), data) == data
    made = torch.load(data, weights_only=True)
    assert made["key"]["train_episodes"] == study.TRAIN_SETTINGS["train_episodes"]
    assert made["train"]["drag"].shape == (24 * 5, 4, 2)  # episodes x steps, robots, axes
    # a training with the rule's flags finds its settings' data there and collects nothing
    stamp = data.stat().st_mtime_ns
    args = parse_args([*study.training_flags("drag_predictor"), "--config", str(profile)])
    again = make_data(replace(args, data=str(data)), load_config(str(profile)))
    assert data.stat().st_mtime_ns == stamp
    assert torch.equal(again["val"]["drag"], made["val"]["drag"])
