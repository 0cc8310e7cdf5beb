"""The shipped default-profile checkpoints reproduce their shipped numbers.

Regenerates one test wind field of the default profile with fluidsim (~30 s), checks it
against the committed ``wind_data/index.csv`` and ``SHA256SUMS``, runs the frozen
evaluation of the shipped full model on that field's episodes and compares each
episode's mean position error with ``checkpoints/reference_eval.json`` within the
tolerance of :mod:`windswarm.evaluation.reference` (the one ``snakemake all`` checks with):
it accepts a field regenerated on other hardware ("equivalent", not bit-identical) and the
last bits that the batch size changes, and refuses another checkpoint's numbers.
"""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest
import torch

from windswarm.agents.registry import get_spec
from windswarm.cli import main as cli
from windswarm.config import CONFIG_DIR, PROJECT_ROOT, load_config, section
from windswarm.evaluation.protocol import EvalConfig, episode_seed, protocol_swarm
from windswarm.evaluation.reference import within
from windswarm.integrity import check_sums, read_sums
from windswarm.swarm import SwarmConfig, SwarmEnv, rollout
from windswarm.training.checkpoint import load_controller
from windswarm.wind import WindBank
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import field_path, write_field
from windswarm.wind.generate import simulate_field
from windswarm.wind.verify import verify_wind

CHECKPOINTS = PROJECT_ROOT / "checkpoints"
REFERENCE = json.loads((CHECKPOINTS / "reference_eval.json").read_text())
MODEL, CHECKPOINT = "full", "full/seed0.pt"


def test_shipped_checkpoints_match_their_manifest():
    listed = read_sums(CHECKPOINTS / "SHA256SUMS")
    assert CHECKPOINT in listed and "reference_eval.json" in listed
    assert check_sums(CHECKPOINTS) == []


@pytest.fixture(scope="module")
def regenerated_test_field(tmp_path_factory):
    config = load_config(CONFIG_DIR / "default.yaml")
    wind = section(config, "wind", WindConfig)
    field_id = wind.test_ids()[0]
    data_dir = tmp_path_factory.mktemp("default_wind")
    for name in ("index.csv", "SHA256SUMS", "fingerprints.nc4"):
        shutil.copy(PROJECT_ROOT / "wind_data" / name, data_dir / name)
    write_field(simulate_field(wind, field_id), wind, field_path(field_id, data_dir))
    return config, field_id, data_dir


def test_regenerated_default_field_matches_the_committed_index(regenerated_test_field, capsys):
    _, field_id, data_dir = regenerated_test_field
    assert verify_wind(data_dir, ids=[field_id]).all_problems() == []
    args = ["verify", str(data_dir), "--ids", str(field_id), "--checkpoints", str(CHECKPOINTS)]
    assert cli(args) == 0


def test_shipped_full_model_reproduces_its_numbers_on_one_test_field(regenerated_test_field):
    config, field_id, data_dir = regenerated_test_field
    reference = REFERENCE[CHECKPOINT]
    episodes = {int(e): v for e, v in reference["episodes"].items() if v["field_id"] == field_id}
    assert episodes, f"no reference episode in field {field_id}"

    eval_cfg = section(config, "evaluation", EvalConfig)
    swarm = protocol_swarm(section(config, "swarm", SwarmConfig), eval_cfg,
                           get_spec(MODEL).prev_compensation)  # fmt: skip
    assert episode_seed(eval_cfg.seed) == reference["episode_seed"]
    controller = load_controller(CHECKPOINTS / CHECKPOINT)
    winds = WindBank.from_files([field_path(field_id, data_dir)])
    torch.set_num_threads(1)
    for episode, expected in sorted(episodes.items()):
        # episode e of the protocol is environment e of its batch: run it alone
        env = SwarmEnv(swarm, winds, 1, reference["episode_seed"], first_env=episode)
        record = rollout(env, controller, fields=torch.zeros(1, dtype=torch.long))
        error = float(record["position_error"].mean())
        # batch size changes BLAS blocking in the last bits, regenerated winds a little more
        assert np.isfinite(error)
        assert within(error, expected["position_error_m"]), (episode, error, expected)


def test_the_reference_tolerance_tells_the_shipped_checkpoints_apart():
    # the tolerance must refuse another model's numbers: every pair of shipped checkpoints
    # differs beyond it in (nearly) every shared episode
    names = sorted(REFERENCE)
    pairs = accepted = 0
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ea, eb = REFERENCE[a]["episodes"], REFERENCE[b]["episodes"]
            for e in set(ea) & set(eb):
                pairs += 1
                accepted += within(ea[e]["position_error_m"], eb[e]["position_error_m"])
    assert pairs > 1000 and accepted / pairs < 0.01


def test_the_conditions_reference_agrees_with_the_studys_committed_compact_results():
    # two committed records of the same evaluations: the reference's per-episode means and
    # the study's compact files (float32); as-run conditions score only the interior robots
    compact = PROJECT_ROOT / "runs" / "default" / "results" / "compact" / "conditions"
    compared, interior = set(), set()
    for protocol in sorted(compact.glob("*/protocol.json")):
        methods = json.loads(protocol.read_text())["methods"]
        with open(protocol.parent / "position_error.csv") as table:
            rows = list(csv.DictReader(table))
        for row in rows:
            name = f"conditions/{row['condition']}/{row['method']}/seed{row['seed']}.pt"
            if name not in REFERENCE:
                continue
            attrs = methods[f"{row['condition']}/{row['method']}"]["attrs"]
            if attrs.get("robots", "all") != "all":
                interior.add(name)
                continue
            episode = REFERENCE[name]["episodes"][row["episode"]]
            assert episode["field_id"] == int(row["field_id"]), (name, row["episode"])
            stored = float(row["position_error_episode_mean"])
            assert within(stored, episode["position_error_m"]), (name, row["episode"])
            compared.add(name)
    listed = {name for name in REFERENCE if name.startswith("conditions/")}
    assert compared | interior == listed and len(compared) >= 28
