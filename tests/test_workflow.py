"""The Snakemake DAG: single targets plan only what they need; shipped models are reused."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from windswarm.config import PROJECT_ROOT, load_config, section
from windswarm.wind.config import WindConfig

DEFAULT = PROJECT_ROOT / "config" / "default.yaml"


def plan(workdir: Path, target: str, profile: Path = DEFAULT) -> dict[str, int]:
    """Rule -> job count of ``snakemake -n <target>`` run in ``workdir``."""
    snakemake = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    cmd = [*snakemake.split(), "-n", "--snakefile", str(PROJECT_ROOT / "Snakefile"),
           "--directory", str(workdir), f"--configfile={profile}", target]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    table = out.stdout.split("Job stats:", 1)[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


@pytest.fixture
def workdir(tmp_path):
    """A fresh working directory holding the committed wind manifests, as a clean clone."""
    (tmp_path / "wind_data").mkdir()
    for name in ("index.csv", "SHA256SUMS"):
        shutil.copy(PROJECT_ROOT / "wind_data" / name, tmp_path / "wind_data" / name)
    return tmp_path


def test_ablation_figure_plans_only_its_own_jobs(workdir):
    jobs = plan(workdir, "figures/ablation.pdf")
    jobs.pop("total")
    assert set(jobs) == {"generate_wind", "verify_wind_field", "train_agent",
                         "evaluate_agent", "evaluate_classical", "plot_ablation"}  # fmt: skip
    assert jobs["plot_ablation"] == 1
    assert jobs["train_agent"] == jobs["evaluate_agent"] == 18  # 5 x 3 seeds + 3 variants
    assert jobs["evaluate_classical"] == 3


def test_shipped_checkpoints_are_evaluated_not_retrained(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    jobs = plan(workdir, "figures/ablation.pdf")
    wind = section(load_config(DEFAULT), "wind", WindConfig)
    # only the 10 test winds are regenerated and checked against the committed index
    assert jobs.get("generate_wind") == jobs.get("verify_wind_field") == len(wind.test_ids())
    assert "train_agent" not in jobs and "check_wind_index" not in jobs
    assert jobs["evaluate_agent"] == 18


def test_conditions_figure_trains_each_condition_and_its_own_baseline(workdir):
    jobs = plan(workdir, "figures/conditions.pdf")
    # 9 trained conditions x the full model + 7 x the Base MLP (sum and layers change only the
    # graph), and 'ours' for both: the study's common protocol (all 50 train fields) differs
    # from the default profile's validation split, so its baseline is its own; 'interior'
    # rescores it
    assert jobs["train_condition"] == jobs["evaluate_condition"] == 18
    assert "train_agent" not in jobs and "evaluate_agent" not in jobs
    assert jobs["evaluate_classical"] == 2  # tracking only and the observer, as in the default
    assert jobs["evaluate_condition_classical"] == 2 * 5  # the 5 conditions with a new simulator
    assert jobs["study_profile_condition"] == 10


def test_budget_figure_runs_one_training_per_model_with_snapshots(workdir):
    jobs = plan(workdir, "figures/budget.pdf")
    # one run per model and seed (2 each) to 16x, scored at 1, 2, 4, 8 and 16x
    assert jobs["train_budget_full"] == jobs["train_budget_mlp_base"] == 2
    assert jobs["evaluate_budget"] == 2 * 2 * 5
    assert jobs["evaluate_budget_classical"] == 2
    assert "train_agent" not in jobs


def test_shipped_study_checkpoints_are_evaluated_not_retrained(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    jobs = plan(workdir, "figures/conditions.pdf")
    assert "train_condition" not in jobs and "train_agent" not in jobs
    assert jobs["evaluate_condition"] == 18
    jobs = plan(workdir, "figures/budget.pdf")
    assert not any(rule.startswith("train_budget") for rule in jobs)
    assert jobs["evaluate_budget"] == 2 * 2 * 5


def test_all_is_the_paper_and_the_studies_have_their_own_target(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    paper = plan(workdir, "all")
    assert not any("condition" in rule or "budget" in rule for rule in paper)
    assert paper["check_reference"] == 1 and "check_reference_studies" not in paper
    studies = plan(workdir, "studies")
    assert studies["check_reference_studies"] == 1 and "check_reference" not in studies
    assert studies["make_conditions_table"] == studies["make_budget_table"] == 1
    assert not any(rule.startswith("train") for rule in studies)
