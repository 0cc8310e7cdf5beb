# ---- studies: conditions (ours -> the authors' as-run, one factor at a time) and budget
#
# Each run of a study is a profile (windswarm study-profile: the running profile with the
# study's keys changed) that the usual train and evaluate commands run. Checkpoints that
# exist (shipped ones) are not retrained, as in rules/train.smk. What each study runs and
# which records its tables read is planned in windswarm.studies.planning (tested in
# tests/studies/); this file declares the rules.
import functools

from windswarm.studies.planning import StudiesPlan, study_file

STUDIES_PLAN = StudiesPlan.from_config(config, CONFIG_DIR)
COND = STUDIES_PLAN.conditions
BUDGET = STUDIES_PLAN.budget
COND_DIR = COND.folder
BUDGET_DIR = BUDGET.folder
# the names the Snakefile and rules/evaluate.smk call
studies_output = functools.partial(
    STUDIES_PLAN.outputs,
    f"{RESULTS}/reference_check_studies.md" if RECORDED_REFERENCE else None,
)
study_learned_results = STUDIES_PLAN.learned_results
study_checkpoints = STUDIES_PLAN.checkpoints


wildcard_constraints:
    condition="|".join(COND.conditions),


rule study_profile_condition:
    input:
        base=PROFILE,
        study=study_file(CONFIG_DIR, "conditions"),
    output:
        f"{COND_DIR}/{{condition}}/profile.yaml",
    shell:
        "windswarm study-profile --base {input.base:q} --study {input.study:q}"
        " --condition {wildcards.condition} --out {output:q} > /dev/null"


rule train_condition:
    input:
        training_inputs(
            f"{CKPT}/conditions/{{condition}}/{{model}}/seed{{seed}}.pt",
            f"{COND_DIR}/{{condition}}/profile.yaml",
        ),
    output:
        pt=f"{CKPT}/conditions/{{condition}}/{{model}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/conditions/{{condition}}/{{model}}/seed{{seed}}.json",
        curves=f"{CKPT}/conditions/{{condition}}/{{model}}/seed{{seed}}.curves.csv",
    log:
        f"{RESULTS}/logs/train_condition/{{condition}}__{{model}}__seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_condition/{{condition}}__{{model}}__seed{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    shell:
        "windswarm train --config {input[0]:q} --model {wildcards.model}"
        " --seed {wildcards.seed} --out {output.pt:q} --curves {output.curves:q}"
        " --threads {threads} > {log:q} 2>&1"


rule evaluate_condition:
    input:
        eval_winds(),
        profile=f"{COND_DIR}/{{condition}}/profile.yaml",
        ckpt=f"{CKPT}/conditions/{{condition}}/{{model}}/seed{{seed}}.pt",
    output:
        nc=f"{COND_DIR}/{{condition}}/eval/{{model}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_condition/{{condition}}__{{model}}__seed{{seed}}.log",
    shell:
        "windswarm evaluate --config {input.profile:q} --method {wildcards.model}"
        " --checkpoint {input.ckpt:q} --out {output.nc:q} > {log:q} 2>&1"


rule evaluate_condition_classical:
    input:
        eval_winds(),
        profile=f"{COND_DIR}/{{condition}}/profile.yaml",
    output:
        nc=f"{COND_DIR}/{{condition}}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_condition/{{condition}}__{{controller}}.log",
    shell:
        "windswarm evaluate --config {input.profile:q} --method {wildcards.controller}"
        " --out {output.nc:q} > {log:q} 2>&1"


# ---- budget: one run per model and seed to its largest multiple, snapshots on the way
rule study_profile_budget:
    input:
        base=PROFILE,
        study=study_file(CONFIG_DIR, "budget"),
    output:
        f"{BUDGET_DIR}/{{model}}/profile.yaml",
    shell:
        "windswarm study-profile --base {input.base:q} --study {input.study:q}"
        " --model {wildcards.model} --out {output:q} > /dev/null"


for _model in BUDGET.runs:
    # one rule per model: its snapshots are outputs, and their number is the model's

    rule:
        name:
            f"train_budget_{_model}"
        input:
            training_inputs(
                f"{CKPT}/budget/{_model}/seed{{seed}}.pt",
                f"{BUDGET_DIR}/{_model}/profile.yaml",
            ),
        output:
            pt=f"{CKPT}/budget/{_model}/seed{{seed}}.pt",
            snapshots=BUDGET.snapshots(_model),
            curves=f"{CKPT}/budget/{_model}/seed{{seed}}.curves.csv",
        log:
            f"{RESULTS}/logs/train_budget/{_model}__seed{{seed}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/train_budget/{_model}__seed{{seed}}.tsv"
        threads: 1
        resources:
            mem_mb=6000,
            runtime=24 * 60,
        params:
            model=_model,
        shell:
            "windswarm train --config {input[0]:q} --model {params.model}"
            " --seed {wildcards.seed} --out {output.pt:q} --curves {output.curves:q}"
            " --threads {threads} > {log:q} 2>&1"


rule evaluate_budget:
    input:
        validation_winds(),
        profile=f"{BUDGET_DIR}/{{model}}/profile.yaml",
        ckpt=lambda w: BUDGET.checkpoint(w.model, w.seed, int(w.multiple)),
    output:
        nc=f"{BUDGET_DIR}/eval/{{model}}/x{{multiple}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_budget/{{model}}__x{{multiple}}__seed{{seed}}.log",
    wildcard_constraints:
        multiple=r"\d+",
    shell:
        "windswarm evaluate --config {input.profile:q} --method {wildcards.model}"
        " --checkpoint {input.ckpt:q} --name x{wildcards.multiple} --out {output.nc:q}"
        " > {log:q} 2>&1"


rule evaluate_budget_classical:
    input:
        validation_winds(),
        profile=f"{BUDGET_DIR}/{next(iter(BUDGET.runs))}/profile.yaml",
    output:
        nc=f"{BUDGET_DIR}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_budget/{{controller}}.log",
    shell:
        "windswarm evaluate --config {input.profile:q} --method {wildcards.controller}"
        " --out {output.nc:q} > {log:q} 2>&1"


# ---- tables and figures
rule make_conditions_table:
    input:
        COND.results(),
        study=study_file(CONFIG_DIR, "conditions"),
    output:
        md=report(
            "figures/conditions_table.md",
            caption="../report/conditions.rst",
            category="5 Beyond the paper",
            subcategory="conditions study",
            labels={"result": "conditions table (Markdown)", "paper": "-"},
        ),
        csv=report(
            "figures/conditions_table.csv",
            caption="../report/conditions.rst",
            category="5 Beyond the paper",
            subcategory="conditions study",
            labels={"result": "conditions table (CSV)", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/make_conditions_table.log",
    params:
        records=COND.record_args(),
        stem="figures/conditions_table",
    shell:
        "windswarm conditions-table --study {input.study:q} --record {params.records:q}"
        " --out {params.stem:q} > {log:q} 2>&1"


rule plot_conditions:
    input:
        "figures/conditions_table.csv",
    output:
        report(
            "figures/conditions.pdf",
            caption="../report/conditions.rst",
            category="5 Beyond the paper",
            subcategory="conditions study",
            labels={"result": "conditions study", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_conditions.log",
    shell:
        "windswarm plot-conditions --table {input:q} --out {output:q} > {log:q} 2>&1"


rule make_budget_table:
    input:
        BUDGET.results(),
    output:
        md=report(
            "figures/budget_table.md",
            caption="../report/budget.rst",
            category="5 Beyond the paper",
            subcategory="budget study",
            labels={"result": "budget table (Markdown)", "paper": "-"},
        ),
        csv=report(
            "figures/budget_table.csv",
            caption="../report/budget.rst",
            category="5 Beyond the paper",
            subcategory="budget study",
            labels={"result": "budget table (CSV)", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/make_budget_table.log",
    params:
        records=BUDGET.record_args(),
        stem="figures/budget_table",
    shell:
        "windswarm budget-table --record {params.records:q} --out {params.stem:q}"
        " > {log:q} 2>&1"


rule plot_budget:
    input:
        "figures/budget_table.csv",
    output:
        report(
            "figures/budget.pdf",
            caption="../report/budget.rst",
            category="5 Beyond the paper",
            subcategory="budget study",
            labels={"result": "budget study", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_budget.log",
    shell:
        "windswarm plot-budget --table {input:q} --out {output:q} > {log:q} 2>&1"


rule study_runs:
    # every evaluation record the studies' tables read
    input:
        STUDIES_PLAN.results(),
