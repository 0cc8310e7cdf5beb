"""The studies' planning: which runs serve which rows, which records feed which table."""

from __future__ import annotations

import pytest

from windswarm.config import CONFIG_DIR, load_config
from windswarm.studies.planning import BudgetPlan, ConditionsPlan, StudiesPlan, study_file

STUDY = {
    "seeds": [0, 1],
    "models": ["full", "mlp_base"],
    "controllers": ["tracking"],
    "conditions": {
        "ours": {"set": {}},
        "interior": {"set": {}, "robots": "interior"},
        "noise": {"set": {"swarm.noise_position": 0.1}, "skip": ["mlp_base"]},
        "layers": {"set": {"train.graph_layers": 3}, "models": ["full"]},
    },
}


def plan(common: dict | None = None) -> ConditionsPlan:
    return ConditionsPlan({**STUDY, "set": common or {}}, "res", "ckpt")


def test_a_study_without_common_keys_reads_the_main_pipeline_for_its_baseline():
    p = plan()
    assert p.served_by("ours", "full") is None and p.served_by("interior", "full") is None
    assert p.served_by("noise", "full") == "noise"
    # a model the condition does not apply to scores the baseline's run
    assert p.served_by("layers", "full") == "layers" and p.served_by("layers", "mlp_base") is None
    # a controller is evaluated again only where the simulator changes (swarm.* keys)
    assert p.served_by("noise", "tracking", learned=False) == "noise"
    assert p.served_by("layers", "tracking", learned=False) is None
    assert p.result("ours", "full", 0) == "res/eval/full/seed0.nc"
    assert p.result("noise", "full", 1) == "res/studies/conditions/noise/eval/full/seed1.nc"
    assert p.result("layers", "tracking") == "res/eval/classical/tracking.nc"


def test_common_keys_make_the_baseline_a_run_of_the_study():
    p = plan({"train.val_fields": 0})  # changes training only: the controllers stay main
    assert p.served_by("ours", "full") == "ours" and p.served_by("interior", "full") == "ours"
    assert p.served_by("interior", "tracking", learned=False) is None
    assert p.trains_models("ours") and not p.trains_models("interior")
    sim = plan({"evaluation.episodes": 3})  # changes the evaluation: the controllers too
    assert sim.served_by("interior", "tracking", learned=False) == "ours"


def test_records_are_one_loop_and_results_its_paths_once_each():
    p = plan()
    records = p.records()
    # 4 conditions x 2 models x 2 seeds, less noise's skipped mlp_base; then 4 controllers
    assert len(records) == 4 * 2 * 2 - 2 + 4
    assert records[0] == ("ours", "full", "res/eval/full/seed0.nc")
    assert records[-1] == ("layers", "tracking", "res/eval/classical/tracking.nc")
    assert ("noise", "mlp_base") not in {(c, m) for c, m, _ in records}
    assert p.results() == sorted({path for _, _, path in records})
    assert p.record_args()[0] == "ours:full:res/eval/full/seed0.nc"
    assert p.own_results() == [
        "res/studies/conditions/layers/eval/full/seed0.nc",
        "res/studies/conditions/layers/eval/full/seed1.nc",
        "res/studies/conditions/noise/eval/classical/tracking.nc",
        "res/studies/conditions/noise/eval/full/seed0.nc",
        "res/studies/conditions/noise/eval/full/seed1.nc",
    ]
    assert p.checkpoints() == [
        "ckpt/conditions/noise/full/seed0.pt",
        "ckpt/conditions/noise/full/seed1.pt",
        "ckpt/conditions/layers/full/seed0.pt",
        "ckpt/conditions/layers/full/seed1.pt",
    ]


BUDGET = {
    "multiples": [1, 2, 4, 8],
    "runs": {"full": {"seeds": [0], "up_to": 8}, "mlp_base": {"seeds": [0, 1], "up_to": 2}},
    "controllers": ["tracking", "observer"],
}


def test_budget_runs_keep_snapshots_below_their_top_multiple():
    b = BudgetPlan(BUDGET, "res", "ckpt", 100)
    assert b.multiples("full") == [1, 2, 4, 8] and b.multiples("mlp_base") == [1, 2]
    assert b.checkpoint("full", 0, 8) == "ckpt/budget/full/seed0.pt"
    assert b.checkpoint("full", 0, 2) == "ckpt/budget/full/seed0.step200.pt"
    assert b.snapshots("mlp_base") == ["ckpt/budget/mlp_base/seed{seed}.step100.pt"]
    assert len(b.checkpoints()) == 4 + 2 * 2
    assert b.records()[:2] == [
        ("full", 1, "res/studies/budget/eval/full/x1/seed0.nc"),
        ("full", 2, "res/studies/budget/eval/full/x2/seed0.nc"),
    ]
    assert b.record_args()[-1] == "observer:0:res/studies/budget/eval/classical/observer.nc"
    assert b.results() == [path for _, _, path in b.records()]


def test_studies_plan_builds_only_the_listed_studies():
    cond, budget = plan(), BudgetPlan(BUDGET, "res", "ckpt", 100)
    none = StudiesPlan([], cond, budget)
    assert none.results() == none.checkpoints() == none.outputs("res/check.md") == []
    only = StudiesPlan(["budget"], cond, budget)
    assert only.results() == budget.results()
    assert only.learned_results() == sorted(r for r in budget.results() if "/classical/" not in r)
    both = StudiesPlan(["conditions", "budget"], cond, budget)
    assert both.outputs("res/check.md")[-1] == "res/check.md"
    assert both.outputs(None) == [
        "figures/conditions.pdf",
        "figures/conditions_table.md",
        "figures/budget.pdf",
        "figures/budget_table.md",
    ]
    assert both.checkpoints() == cond.checkpoints() + budget.checkpoints()


@pytest.mark.parametrize("profile", ["default", "smoke"])
def test_the_shipped_studies_plan_what_the_workflow_runs(profile):
    # the job counts of `snakemake -n studies` (train_condition, evaluate_condition, ...)
    config = load_config(CONFIG_DIR / f"{profile}.yaml")
    p = StudiesPlan.from_config(config, CONFIG_DIR)
    assert len(p.conditions.checkpoints()) == 18
    own = p.conditions.own_results()
    assert len([r for r in own if "/classical/" not in r]) == 18
    assert len([r for r in own if "/classical/" in r]) == 10
    if "budget" in p.studies:
        assert len(p.budget.checkpoints()) == 20 and len(p.budget.results()) == 22
    assert study_file(CONFIG_DIR, "budget").endswith("config/studies/budget.yaml")
