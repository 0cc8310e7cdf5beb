"""The studies' scores and tables, on the real evaluation files of the session fixtures."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from windswarm.config import ConfigError, load_config
from windswarm.evaluation.results import ResultsError
from windswarm.studies import budget, conditions
from windswarm.studies.profiles import budget_profile, condition_profile, load_study
from windswarm.studies.scores import field_scores, interior_robots


def test_interior_robots_are_those_off_the_border():
    assert interior_robots(25).tolist() == [6, 7, 8, 11, 12, 13, 16, 17, 18]
    assert interior_robots(9).tolist() == [4]
    with pytest.raises(ValueError, match="n = 4"):
        interior_robots(4)


@pytest.mark.parametrize("robots", ["all", "interior"])
def test_field_scores_average_the_table_instants_then_the_episodes_of_each_field(
    eval_files, robots
):
    path = eval_files["full", 0]
    scores, fields, _ = field_scores(path, robots)
    with xr.open_dataset(path) as ds:
        err = ds["position_error"].isel(method=0, seed=0)
        if robots == "interior":
            err = err.isel(robot=[4])  # the centre of the 3 x 3 team
        per_step = err.mean("robot")
        # the fixture's table times are 0, 1, 2 s: the instants are 1 and 2 s
        idx = [int(np.argmin(np.abs(ds["time"].values - t))) for t in (1.0, 2.0)]
        episode = per_step.isel(time=idx).mean("time").values
        ids = ds["field_id"].values
    expected = [episode[ids == f].mean() for f in np.unique(ids)]
    assert fields.tolist() == sorted(set(ids.tolist())) and scores.shape == (1, 2)
    np.testing.assert_allclose(scores[0], expected, rtol=1e-6)


def _study(tmp_path, text):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    return load_study(path)


STUDY = """
seeds: [0]
models: [full, mlp_base]
controllers: [tracking, observer]
conditions:
  ours: {label: ours, set: {}}
  interior: {label: interior robots, set: {}, robots: interior}
  noise: {label: noise, set: {swarm.noise_position: 0.1}, skip: [mlp_base]}
"""


def test_conditions_table_ratio_is_the_ratio_of_the_means_with_its_interval(tmp_path, eval_files):
    study = _study(tmp_path, STUDY)
    records = {}
    for cond in ("ours", "interior"):
        for method in ("full", "mlp_base", "tracking", "observer"):
            records[cond, method] = [str(eval_files[method, 0])]
    records["ours", "full"].append(str(eval_files["full", 1]))  # two seeds stack
    rows = conditions.build_rows(study, records, reps=300, allow_missing=True)
    by = {(r.condition, r.method): r for r in rows}
    assert {c for c, _ in by} == {"ours", "interior"}  # noise has no records: left out
    full, track = by["ours", "full"], by["ours", "tracking"]
    assert full.seeds == 2 and track.seeds == 1 and full.fields == 2
    assert full.ratio == pytest.approx(full.error / track.error)
    assert full.ratio_low <= full.ratio <= full.ratio_high
    # the paper's ordering: full over Base MLP, paired over the same fields, on the full row only
    mlp = by["ours", "mlp_base"]
    assert full.vs_mlp == pytest.approx(full.error / mlp.error)
    assert full.vs_mlp_low <= full.vs_mlp <= full.vs_mlp_high
    assert np.isnan(mlp.vs_mlp) and np.isnan(track.vs_mlp)
    assert by["interior", "full"].robots == "interior"
    assert by["interior", "full"].error != pytest.approx(by["ours", "full"].error)
    conditions.write_markdown(rows, tmp_path / "t.md")
    conditions.write_csv(rows, tmp_path / "t.csv")
    assert "| ours | all |" in (tmp_path / "t.md").read_text()
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 1 + len(rows)
    for method in ("full", "tracking", "observer"):  # the Base MLP is skipped under noise
        records["noise", method] = [str(eval_files[method, 0])]
    rows = conditions.build_rows(study, records, reps=300)
    skipped = next(r for r in rows if (r.condition, r.method) == ("noise", "mlp_base"))
    assert skipped.seeds == 0 and np.isnan(skipped.error) and skipped.source == "not run"
    conditions.write_markdown(rows, tmp_path / "t.md")
    assert "| noise | all |" in (tmp_path / "t.md").read_text()
    assert "not run" in (tmp_path / "t.md").read_text()
    noise_full = next(r for r in rows if (r.condition, r.method) == ("noise", "full"))
    assert np.isnan(noise_full.vs_mlp)  # no Base MLP trained under noise: no ordering claimed
    del records["interior", "observer"]
    with pytest.raises(ResultsError, match=r"condition 'interior': no record for \['observer'\]"):
        conditions.build_rows(study, records, reps=300, allow_missing=True)


def test_budget_table_reads_updates_from_the_checkpoint_sidecar(tmp_path, eval_files, checkpoints):
    records = {("full", "1"): [str(eval_files["full", 0])]}
    records["tracking", "0"] = [str(eval_files["tracking", 0])]
    rows = budget.build_rows(records, reps=300)
    side = json.loads(checkpoints["full", 0].with_suffix(".json").read_text())
    full = next(r for r in rows if r.method == "full")
    assert full.updates == side["updates"] > 0 and full.transitions == side["global_step"]
    assert full.seeds == 1 and float(full.seed_errors) == pytest.approx(full.error, rel=1e-5)
    # two seeds pool into one interval; each seed's own mean and ratio are kept beside it
    records["full", "1"].append(str(eval_files["full", 1]))
    rows = budget.build_rows(records, reps=300)
    full = next(r for r in rows if r.method == "full")
    track = next(r for r in rows if r.method == "tracking")
    errors = [float(v) for v in full.seed_errors.split()]
    ratios = [float(v) for v in full.seed_ratios.split()]
    assert full.seeds == 2 and len(errors) == len(ratios) == 2 and errors[0] != errors[1]
    assert np.mean(errors) == pytest.approx(full.error, rel=1e-5)
    assert ratios == pytest.approx([e / track.error for e in errors], rel=1e-5)
    assert full.error_low <= min(errors) and max(errors) <= full.error_high
    budget.write_markdown(rows, tmp_path / "b.md")
    assert f"| {ratios[0]:.2f}, {ratios[1]:.2f} |" in (tmp_path / "b.md").read_text()
    with pytest.raises(ResultsError, match="no record of tracking only"):
        budget.build_rows({("full", "1"): records["full", "1"]}, reps=300)


def test_study_profiles_change_only_their_keys_and_name_a_wrong_one(tmp_path, eval_profile):
    base = load_config(eval_profile)
    study = _study(tmp_path, STUDY)
    noise = condition_profile(study, "noise", base)
    assert noise["swarm"]["noise_position"] == 0.1
    assert noise["checkpoint_dir"] == f"{base['checkpoint_dir']}/conditions/noise"
    same = {k: v for k, v in noise["swarm"].items() if k != "noise_position"}
    assert same == {k: v for k, v in base["swarm"].items() if k != "noise_position"}
    assert noise["train"] == base["train"] and noise["wind"] == base["wind"]
    assert condition_profile(study, "ours", base)["checkpoint_dir"] == base["checkpoint_dir"]
    bad = _study(tmp_path, STUDY.replace("swarm.noise_position", "swarm.noise_postion"))
    with pytest.raises(ConfigError, match="noise_postion"):
        condition_profile(bad, "noise", base)
    with pytest.raises(ConfigError, match="no condition 'wind'"):
        condition_profile(study, "wind", base)
    # a study-wide protocol reaches every condition, the baseline included, and a
    # condition's own keys win over it
    pinned = _study(tmp_path, "set: {train.val_fields: 0, swarm.noise_position: 0.5}\n" + STUDY)
    ours, noise = (condition_profile(pinned, c, base) for c in ("ours", "noise"))
    assert ours["checkpoint_dir"] == f"{base['checkpoint_dir']}/conditions/ours"
    assert ours["train"]["val_fields"] == noise["train"]["val_fields"] == 0
    assert (ours["swarm"]["noise_position"], noise["swarm"]["noise_position"]) == (0.5, 0.1)
    with pytest.raises(ConfigError, match="'set'"):
        _study(tmp_path, "set: [train.val_fields]\n" + STUDY)
    runs = _study(tmp_path, "multiples: [1, 2, 4]\nruns: {full: {seeds: [0], up_to: 4}}\n")
    prof = budget_profile(runs, "full", base)
    steps = base["train"]["total_timesteps"]
    assert prof["train"]["total_timesteps"] == 4 * steps
    assert prof["train"]["snapshots"] == [steps, 2 * steps]
