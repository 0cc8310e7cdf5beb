"""The DAG of the anticipation study (rules/anticipation.smk): shipped drag predictors are
evaluated, never retrained; without them, one data collection feeds every training; the
ablation reads the paper-noise records."""

from __future__ import annotations

import shutil

from test_workflow import plan, workdir  # noqa: F401 (the fixture)

from windswarm.config import PROJECT_ROOT
from windswarm.studies import drag_predictor as study

SEEDS = 3  # workflow.train_seeds of the default profile


def test_shipped_predictors_are_evaluated_at_every_level_not_retrained(workdir):  # noqa: F811
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    jobs = plan(workdir, "anticipation")
    assert "train_drag_predictor" not in jobs and "collect_drag_predictor_data" not in jobs
    assert jobs["evaluate_drag_predictor"] == len(study.NOISE_LEVELS)
    assert jobs["make_drag_predictor_table"] == jobs["plot_anticipation"] == 1
    # the correlation figure reads the 5 validation fields, no other train field
    assert jobs["verify_wind_field"] == 10 + 5
    # the ablation reads the paper level's records only
    jobs = plan(workdir, "figures/ablation_table.md")
    assert jobs["evaluate_drag_predictor"] == 1 and "make_drag_predictor_table" not in jobs


def test_without_checkpoints_one_collection_feeds_every_training(workdir):  # noqa: F811
    jobs = plan(workdir, "anticipation")
    assert jobs["collect_drag_predictor_data"] == 1
    assert jobs["train_drag_predictor"] == len(study.LEARNED) * SEEDS
    assert jobs["evaluate_drag_predictor"] == len(study.NOISE_LEVELS)
