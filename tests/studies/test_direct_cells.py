"""The cells of the direct-optimisation study: their profiles validate, the authors' cell
runs in the authors' winds, and a SAC row is scored only where it trained in the cell."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from windswarm.config import CONFIG_DIR, load_config
from windswarm.studies import direct
from windswarm.studies.direct import (
    CELL,
    CELLS,
    GRID,
    cell_profile,
    methods,
    sac_check,
    write_profile,
)
from windswarm.studies.planning import study_file
from windswarm.studies.profiles import load_study
from windswarm.training.direct import snapshots_path
from windswarm.wind.release import AUTHORS_WIND


def _flat(profile: dict, prefix: str = "") -> dict:
    """``{"swarm.noise_position": 0.1, ...}`` of a nested profile."""
    out = {}
    for key, value in profile.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def test_the_cells_are_the_issues_in_order_and_write_valid_profiles(tmp_path):
    assert [c.name for c in CELLS] == ["default", "noise0", "substep", "authors"]
    base = load_config("config/default.yaml")
    for cell in CELLS[1:]:
        path = write_profile(cell, tmp_path)
        assert path == tmp_path / f"{cell.name}.yaml"
        profile = _flat(load_config(path))  # the schema's validation, as the optimiser's
        assert cell.changes and all(profile[k] == v for k, v in cell.changes.items())
        assert profile.pop("profile") == f"default/direct/{cell.name}"
        # nothing else changed
        same = {k: v for k, v in _flat(base).items() if k not in {*cell.changes, "profile"}}
        assert {k: v for k, v in profile.items() if k not in cell.changes} == same
        assert cell.config == f"results/direct/profiles/{cell.name}.yaml"
        assert cell.records == Path("results/direct/eval") / cell.name
        for run in cell.runs:
            assert run.checkpoint == Path("checkpoints/direct") / cell.name / f"{run.name}.pt"
            assert (run.policy, run.method) in {("linear", "apg"), ("full", "apg")}
            assert run.args == direct.APG_BUDGET
    assert CELL["noise0"].changes == {
        "swarm.noise_position": 0.0, "swarm.noise_velocity": 0.0, "swarm.noise_pressure": 0.0,
    }  # fmt: skip
    assert load_config(tmp_path / "substep.yaml")["swarm"]["prediction_state"] == "true_state"


def test_the_authors_cell_runs_in_the_authors_winds():
    # the cell's keys are the conditions study's winds.authors set, which
    # tests/studies/test_planning.py checks against the release's AUTHORS_WIND
    study = load_study(study_file(CONFIG_DIR, "conditions"))
    assert CELL["authors"].changes == study["winds"]["authors"]["set"]
    assert CELL["authors"].changes["wind_dir"] == "wind_data/authors"
    assert CELL["authors"].changes["wind.forcing_rate"] == AUTHORS_WIND.forcing_rate
    # SAC rows only where a SAC model trained in the cell
    assert not CELL["noise0"].sac and not CELL["substep"].sac
    names = [m.name for m in methods(CELL["authors"])]
    assert names[:3] == ["tracking", "sac_full", "sac_mlp_base"] and len(names) == 3 + 4


def _sidecar(tmp_path: Path, source: str, **profile) -> Path:
    """A copy of a real SAC sidecar with its training profile's keys replaced."""
    ckpt = tmp_path / "seed0.pt"
    shutil.copy(Path(source).with_suffix(".json"), ckpt.with_suffix(".json"))
    side = json.loads(ckpt.with_suffix(".json").read_text())
    side["profile"].update(profile)
    ckpt.with_suffix(".json").write_text(json.dumps(side))
    return ckpt


def test_a_sac_row_is_scored_only_in_its_own_winds_and_training(tmp_path):
    default, authors = cell_profile(CELLS[0]), cell_profile(CELL["authors"])
    assert sac_check("checkpoints/full/seed0.pt", default) == ([], "")
    accepted, refusal = sac_check("checkpoints/full/seed0.pt", authors)
    assert not accepted and "wind_data/authors" in refusal
    # the conditions study's authors_ours model: the authors' winds, trained on all 50
    # train fields (val_fields 0), which the evaluation accepts with a note
    ours = _sidecar(
        tmp_path,
        "checkpoints/conditions/ours/full/seed0.pt",
        wind_dir=authors["wind_dir"],
        wind=authors["wind"],
    )
    accepted, refusal = sac_check(ours, authors)
    assert refusal == "" and accepted == ["train.val_fields: trained 0, profile 5"]
    assert "other winds" in sac_check(ours, dict(authors, wind=default["wind"]))[1]
    # another weight-changing train key is refused
    side = json.loads(ours.with_suffix(".json").read_text())
    side["train"]["gamma"] = 0.5
    ours.with_suffix(".json").write_text(json.dumps(side))
    accepted, refusal = sac_check(ours, authors)
    assert not accepted and "train.gamma" in refusal


def test_the_table_lists_a_cell_without_tracking_record_as_not_run(tmp_path, monkeypatch):
    monkeypatch.setattr(direct, "RECORDS", tmp_path / "eval")
    monkeypatch.setattr(direct, "OUT", tmp_path / "out")
    direct.write_table(reps=10, seed=0)
    text = (tmp_path / "out" / "direct_table.md").read_text()
    for cell in CELLS:
        assert f"(`{cell.name}`: " in text
    assert text.count("Not run: no tracking-only record") == len(CELLS)
    assert "pressure cell (`swarm.pressure_model: dynamic`) is not run" in text
    for name in ("direct_table.csv", "episodes.csv"):
        assert (tmp_path / "out" / name).read_text().startswith("cell,")


@pytest.mark.parametrize("stage", ["train", "evaluate", "table"])
def test_the_command_line_names_the_cells(stage):
    with pytest.raises(SystemExit):
        direct.main([stage, "--cells", "pressure"])  # not run, so not a choice


def test_a_cells_snapshots_never_overwrite_the_default_cells():
    paths = [snapshots_path(run.checkpoint) for cell in CELLS for run in cell.runs]
    assert len(set(paths)) == len(paths)
    for run in GRID:  # the default cell's snapshots stay where they were
        assert snapshots_path(run.checkpoint) == Path(f"results/direct/snapshots/{run.name}.pt")
