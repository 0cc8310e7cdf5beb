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
    # release 2: 10 conditions train (2 models, or the full model alone for sum and layers);
    # the authors' winds (where the profile runs them): 5 conditions x both models, 2 seeds
    # for ours and all as-run: 14 checkpoints
    authors = 14 if "authors" in config["workflow"]["study_winds"] else 0
    assert len(p.conditions.checkpoints()) == 20 + authors
    own = p.conditions.own_results()
    learned = [r for r in own if "/classical/" not in r and "/baselines/" not in r]
    assert len(learned) == 20 + authors
    assert len([r for r in own if "/classical/" in r]) == 12 + 10 * bool(authors)
    assert len([r for r in own if "/baselines/" in r]) == 20 * bool(authors)
    if "budget" in p.studies:
        assert len(p.budget.checkpoints()) == 20 and len(p.budget.results()) == 22
    # what the reference check reads: one evaluation per checkpoint (no baseline, no
    # classical record: they have no checkpoint to compare)
    assert len(p.learned_results()) == len(p.checkpoints())
    assert study_file(CONFIG_DIR, "budget").endswith("config/studies/budget.yaml")


WINDS_STUDY = {
    **STUDY,
    "winds": {
        "strong": {
            "set": {"wind_dir": "winds/strong", "wind.forcing_rate": 1.0},
            "baselines": ["residual"],
        }
    },
    "conditions": {
        **STUDY["conditions"],
        "strong_ours": {"set": {}, "winds": "strong", "seeds": [0]},
        "strong_noise": {"set": {"swarm.noise_position": 0.1}, "winds": "strong"},
    },
}


def test_a_wind_release_adds_its_conditions_only_where_the_profile_runs_it():
    off = ConditionsPlan(WINDS_STUDY, "res", "ckpt")
    assert off.conditions == list(STUDY["conditions"]) and off.wind_dirs() == {}
    p = ConditionsPlan(WINDS_STUDY, "res", "ckpt", ("strong",))
    assert p.conditions[-2:] == ["strong_ours", "strong_noise"]
    # the release's keys count as the condition's own: an empty condition trains anew, and
    # its controllers run again (the winds are part of what a controller meets)
    assert p.changes("strong_ours") == {"wind_dir": "winds/strong", "wind.forcing_rate": 1.0}
    assert p.served_by("strong_ours", "full") == "strong_ours"
    assert p.served_by("strong_ours", "tracking", learned=False) == "strong_ours"
    assert p.wind_dir("strong_noise") == "winds/strong" and p.wind_dir("noise") is None
    assert p.wind_dirs() == {"winds/strong": "strong_ours"}
    assert p.seeds("strong_ours") == [0] and p.seeds("strong_noise") == [0, 1]
    assert p.baselines("strong_noise") == ["residual"] and p.baselines("noise") == []
    assert p.baseline_level("strong_noise") == "as_run"
    assert p.baseline_level("strong_ours") == "paper"
    assert ("strong_ours", "residual", "res/studies/conditions/strong_ours/eval/baselines/"
            "residual.nc") in p.records()  # fmt: skip
    assert "ckpt/conditions/strong_ours/full/seed1.pt" not in p.checkpoints()
    assert "ckpt/conditions/strong_noise/mlp_base/seed1.pt" in p.checkpoints()


def test_the_authors_winds_of_the_study_are_the_release_files_parameters():
    from windswarm.studies.profiles import load_study
    from windswarm.wind.release import AUTHORS_WIND

    study = load_study(study_file(CONFIG_DIR, "conditions"))
    keys = study["winds"]["authors"]["set"]
    assert keys.pop("wind_dir") == "wind_data/authors"
    for dotted, value in keys.items():
        assert getattr(AUTHORS_WIND, dotted.removeprefix("wind.")) == value, dotted
    changed = {
        f for f in AUTHORS_WIND.__dataclass_fields__
        if getattr(AUTHORS_WIND, f) != getattr(type(AUTHORS_WIND)(), f)
    }  # fmt: skip
    assert changed == {k.removeprefix("wind.") for k in keys}  # and no key is left out


def test_a_condition_naming_an_unknown_release_is_refused(tmp_path):
    from windswarm.config import ConfigError
    from windswarm.studies.profiles import load_study

    path = tmp_path / "c.yaml"
    path.write_text(
        "seeds: [0]\nmodels: [full]\ncontrollers: [tracking]\n"
        "conditions:\n  a: {set: {}, winds: stronger}\n"
    )
    with pytest.raises(ConfigError, match=r"conditions.a.winds = 'stronger': no such entry"):
        load_study(path)


def test_a_release_condition_reads_its_own_verified_winds_and_exports_its_own_cells():
    p = ConditionsPlan(WINDS_STUDY, "res", "ckpt", ("strong",))
    assert p.verified("noise", ["006"]) == ["res/verified/wind_006.ok"]  # the main pipeline's
    assert p.verified("strong_noise", ["006"]) == [
        "res/studies/conditions/verified/winds/strong/wind_006.ok"
    ]
    assert p.robots("interior") == "interior" and p.robots("strong_ours") == "all"
    records = p.export_records("strong_ours")
    assert records and all(r.startswith("strong_ours:") for r in records)
    assert "strong_ours:residual:res/studies/conditions/strong_ours/eval/baselines/residual.nc" in (
        records
    )


def test_the_studies_target_adds_compact_results_and_the_releases():
    cond = ConditionsPlan(WINDS_STUDY, "res", "ckpt", ("strong",))
    budget = BudgetPlan(
        {"multiples": [1, 2], "runs": {"full": {"seeds": [0], "up_to": 2}},
         "controllers": ["tracking"]}, "res", "ckpt", 100)  # fmt: skip
    plan = StudiesPlan(["conditions", "budget"], cond, budget)
    targets = plan.targets("res/check.md")
    assert targets[: len(plan.outputs("res/check.md"))] == plan.outputs("res/check.md")
    compact = [t for t in targets if "/compact/" in t]
    assert len(compact) == len(cond.conditions) + 1
    assert "res/compact/conditions/strong_noise/position_error.csv" in compact
    assert "res/compact/budget/position_error.csv" in compact
    assert targets[-2:] == [
        "res/studies/conditions/verified/winds/strong/all.txt",
        "figures/re_evolution_releases.pdf",
    ]
    off = StudiesPlan(["budget"], ConditionsPlan(WINDS_STUDY, "res", "ckpt"), budget)
    assert off.wind_outputs() == [] and off.compact_outputs() == [
        "res/compact/budget/position_error.csv"
    ]
