"""The ablation table and figure with the rows beyond the paper (the tuned estimators and the
drag predictors), from real evaluation files of the workflow's commands, and the drag
predictor study's steps as the workflow runs them."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

import numpy as np
import pytest
import torch
import xarray as xr

from windswarm.evaluation import baselines, table
from windswarm.plots import ablation
from windswarm.studies import drag_predictor as study
from windswarm.training.drag_predictor import Args, train

# constants written by hand into a choices file (what `baselines tune` would have chosen)
CHOSEN = {
    "residual": {"gain": 0.9},
    "decoded_tracking_reward": {"gain": 0.9, "tracking_gain": 0.0, "velocity_gain": 1.0},
    "decoded_tracking_position": {"gain": 0.5, "tracking_gain": 3.0, "velocity_gain": 0.0},
    "extrapolating": {"gain": 1.0},
    "lowpass_observer": {"cutoff_hz": 4.0},
    "fused_observer": {"weight": 0.1, "length": 0.8},
}
SEEDS = (0, 1)


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def beyond(eval_profile, tmp_path_factory):
    """Paper-noise records of the estimators and the predictors: {"estimators", "predictors",
    "study"} -> paths, and the study's records folder and checkpoints."""
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("beyond")
    choices = root / "choices.csv"
    with open(choices, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(baselines.CHOICE_HEADER)
        for row, params in CHOSEN.items():
            method = baselines.ROWS[baselines.ROW_NAMES.index(row)].method
            writer.writerow(["paper", row, method, "position", json.dumps(params), "", ""])
    argv = ["evaluate", "--config", eval_profile, "--choices", str(choices), "--noise", "paper"]
    argv += ["--rows", *CHOSEN, "--out-dir", str(root / "baselines")]
    assert baselines.main(argv) == 0

    checkpoints = root / "checkpoints"
    small = dict(train_episodes=4, val_episodes=2, num_envs=2, skip_steps=5, window=3, hidden=16)
    small.update(epochs=2, batch_size=16, stride=1)
    for name in study.LEARNED:
        for seed in SEEDS:
            out = checkpoints / name / f"seed{seed}.pt"
            args = Args(config=eval_profile, data=str(root / "data.pt"), seed=seed, out=str(out))
            train(replace(args, neighbours=name == study.LEARNED[0], **small))
    records = root / "records"
    argv = ["--config", eval_profile, "--noise", "paper", "--seeds", *map(str, SEEDS)]
    argv += ["--checkpoints", str(checkpoints), "--records", str(records), "--records-only"]
    assert study.main(argv) == 0
    return dict(
        estimators=[root / "baselines" / f"{row}.nc" for row in CHOSEN],
        predictors=[
            study.record_path(records, "paper", n, s) for n in study.LEARNED for s in SEEDS
        ],
        records=records,
        checkpoints=checkpoints,
        argv=argv,
    )


def test_the_rows_beyond_the_paper_join_without_changing_the_papers(eval_files, beyond, tmp_path):
    paper_only = [str(p) for p in eval_files.values()]
    assert table.main(["--results", *paper_only, "--out-dir", str(tmp_path / "paper")]) == 0
    extra = [*map(str, beyond["estimators"]), *map(str, beyond["predictors"])]
    assert table.main(["--results", *paper_only, *extra, "--out-dir", str(tmp_path / "all")]) == 0

    rows = _read(tmp_path / "all" / "ablation_table.csv")
    order = list(dict.fromkeys((r["block"], r["method"]) for r in rows))
    assert [b for b, _ in order] == ["paper"] * 3 + ["classical"] * 2 + ["estimators"] * 6 + [
        "predictors"
    ] * 2
    assert [m for b, m in order if b == "estimators"] == list(table.ESTIMATORS)
    assert [m for b, m in order if b == "predictors"] == list(study.LEARNED)
    labels = {r["method"]: r["label"] for r in rows}
    # each row beyond the paper names its constants: the estimators' chosen values, the
    # predictors' architecture (window 3 and hidden 16 of the test's training)
    assert labels["residual"] == "Residual feedback -g eps (gain 0.9)"
    assert labels["fused_observer"] == "Neighbour-fused observer (weight 0.1, length 0.8 m)"
    assert labels["drag_predictor"] == study.predictor_label(
        "Cooperative drag predictor", 3, 16, 1.0
    )
    assert labels["drag_predictor_noneigh"].startswith("Drag predictor, no neighbours (window 3")
    est = {(r["method"], r["column"]): r for r in rows}
    assert est["drag_predictor", "1 s"]["n_seeds"] == "2"
    assert est["drag_predictor", "1 s"]["ci_method"] == "bootstrap"

    # the predictor's cell is the mean over its records (seeds x episodes) of the robot-mean
    # error at 1 s: read from the files here, independently of the table's code
    values = []
    for path in beyond["predictors"][: len(SEEDS)]:
        with xr.open_dataset(path) as ds:
            i = int(np.argmin(np.abs(ds["time"].values - 1.0)))
            values.append(ds["position_error"].isel(method=0, seed=0, time=i).mean("robot"))
    expected = float(np.mean([v.values for v in values]))
    assert float(est["drag_predictor", "1 s"]["point"]) == pytest.approx(expected, abs=2e-6)

    # the paper's rows keep every number (only the bold of a column may move to a new row)
    before = {
        (r["method"], r["column"]): r for r in _read(tmp_path / "paper" / "ablation_table.csv")
    }
    keys = ("label", "point", "ci_low", "ci_high", "n_seeds", "ci_method", "reynolds")
    for key, r in before.items():
        assert {k: est[key][k] for k in keys} == {k: r[k] for k in keys}, key
    comparison = [(tmp_path / d / "paper_comparison.md").read_text() for d in ("paper", "all")]
    assert comparison[0] == comparison[1]
    md = (tmp_path / "all" / "ablation_table.md").read_text()
    assert md.index("Classical estimators beyond") < md.index("Learned drag predictors beyond")

    out = tmp_path / "ablation.pdf"
    assert ablation.main(["--results", *paper_only, *extra, "--out", str(out)]) == 0
    assert out.stat().st_size > 1000 and out.with_suffix(".png").stat().st_size > 1000


def test_the_study_table_reads_the_records_without_evaluating_again(beyond, tmp_path):
    stamps = {p: p.stat().st_mtime_ns for p in beyond["records"].rglob("*.nc")}
    assert len(stamps) == len(study.runs(list(SEEDS)))  # one level: 3 classical + 2 x 2 seeds
    argv = [a for a in beyond["argv"] if a != "--records-only"]
    assert study.main([*argv, "--reuse", "--out-dir", str(tmp_path)]) == 0
    assert {p: p.stat().st_mtime_ns for p in beyond["records"].rglob("*.nc")} == stamps
    summary = _read(tmp_path / "summary.csv")
    assert [r["method"] for r in summary] == [*study.CLASSICAL, *study.LEARNED]
    assert {r["method"]: r["n_seeds"] for r in summary}["drag_predictor"] == str(len(SEEDS))
    contrasts = [r["contrast"] for r in _read(tmp_path / "differences.csv")]
    assert contrasts == [f"{a} - {b}" for a, b in study.CONTRASTS]
    results = json.loads((tmp_path / "drag_predictor.json").read_text())
    assert len(results["checkpoints"]) == len(study.LEARNED) * len(SEEDS)
    with pytest.raises(SystemExit):  # the summary needs its folder
        study.main(argv)
