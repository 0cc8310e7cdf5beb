# ---- studies: conditions (ours -> the authors' as-run, one factor at a time) and budget
#
# Each run of a study is a profile (windswarm study-profile: the running profile with the
# study's keys changed) that the usual train and evaluate commands run. Checkpoints that
# exist (shipped ones) are not retrained, as in rules/train.smk. What each study runs and
# which records its tables read is planned in windswarm.studies.planning (tested in
# tests/studies/); this file declares the rules.
import functools
import os
import re
from pathlib import Path

from windswarm.studies.planning import StudiesPlan, study_file

STUDIES_PLAN = StudiesPlan.from_config(config, CONFIG_DIR)
COND = STUDIES_PLAN.conditions
BUDGET = STUDIES_PLAN.budget
COND_DIR = COND.folder
BUDGET_DIR = BUDGET.folder
STUDY_COMPACT = f"{RESULTS}/compact"  # the studies' compact per-episode results
# the names the Snakefile and rules/evaluate.smk call: the figures and tables, the compact
# per-episode results and the wind releases the conditions study adds
studies_output = functools.partial(
    STUDIES_PLAN.targets,
    f"{RESULTS}/reference_check_studies.md" if RECORDED_REFERENCE else None,
)
study_learned_results = STUDIES_PLAN.learned_results
study_checkpoints = STUDIES_PLAN.checkpoints


wildcard_constraints:
    condition="|".join(COND.conditions),


# ---- conditions: the wind releases the study adds (winds: in the study file), e.g.
# wind_data/authors. Their files come from the profile of their first condition, and are
# checked against their committed manifests as the profile's own are (rules/wind.smk).
STUDY_WINDS = COND.wind_dirs()
COND_WINDS = {c: COND.wind_dir(c) or WIND_DIR for c in COND.conditions}


if STUDY_WINDS:

    wildcard_constraints:
        study_winds="|".join(re.escape(d) for d in STUDY_WINDS),

    rule generate_study_wind:
        # the profile of the release's first condition is written here, not taken from
        # study_profile_condition: a job-made input would resimulate present files. Sources
        # only, and ancient: an edited study file must not make Snakemake resimulate a release
        input:
            base=ancient(PROFILE),
            study=ancient(study_file(CONFIG_DIR, "conditions")),
        output:
            nc="{study_winds}/wind_{id}.nc",
        log:
            f"{COND_DIR}/logs/generate_wind/{{study_winds}}/{{id}}.log",
        threads: 1
        resources:
            mem_mb=2000,
            runtime=30,
        params:
            condition=lambda w: STUDY_WINDS[w.study_winds],
            profile=lambda w: f"{COND_DIR}/logs/generate_wind/{w.study_winds}/{w.id}.yaml",
        shell:
            "windswarm study-profile --base {input.base:q} --study {input.study:q}"
            " --condition {params.condition} --out {params.profile:q} > {log:q} 2>&1"
            " && OMP_NUM_THREADS=1 windswarm generate-wind --config {params.profile:q}"
            " --id {wildcards.id} --out {output.nc:q} >> {log:q} 2>&1"

    rule verify_study_wind_field:
        input:
            nc="{study_winds}/wind_{id}.nc",
            index=ancient("{study_winds}/index.csv"),
            sums=ancient("{study_winds}/SHA256SUMS"),
        output:
            f"{COND_DIR}/verified/{{study_winds}}/wind_{{id}}.ok",
        log:
            f"{COND_DIR}/logs/verify_wind/{{study_winds}}/{{id}}.log",
        params:
            data_dir=lambda w, input: os.path.dirname(input.index),
        shell:
            "windswarm verify {params.data_dir:q} --ids {wildcards.id} > {output:q} 2> {log:q}"

    rule plot_re_evolution_releases:
        # Re(t) of release 2 and of each release the study adds, beside the paper's values
        input:
            index=[f"{WIND_DIR}/index.csv"] + [f"{d}/index.csv" for d in STUDY_WINDS],
            nc=wind_files()
            + [f"{d}/wind_{i}.nc" for d in STUDY_WINDS for i in FIELD_IDS],
        output:
            report(
                "figures/re_evolution_releases.pdf",
                caption="../report/re_evolution.rst",
                category="5 Beyond the paper",
                subcategory="conditions study",
                labels={
                    "result": "Reynolds number of both wind releases",
                    "paper": "Fig. 3",
                },
            ),
        log:
            f"{COND_DIR}/logs/plot_re_evolution_releases.log",
        params:
            dirs=[WIND_DIR] + list(STUDY_WINDS),
            labels=["release 2"] + [COND.winds(c) for c in STUDY_WINDS.values()],
        shell:
            "windswarm plot-re-evolution --data-dir {params.dirs:q} --label {params.labels:q}"
            " --out {output:q} > {log:q} 2>&1"

    rule study_winds:
        # the winds-only route of the added releases (wind_data/authors/README.md): built,
        # checked against their committed manifests, verified, and their Re figure
        input:
            STUDIES_PLAN.wind_outputs(),

    rule verify_study_winds:
        # the whole release: every field, extra files and an edited index
        input:
            nc=lambda w: [f"{w.study_winds}/wind_{i}.nc" for i in FIELD_IDS],
            index="{study_winds}/index.csv",
        output:
            f"{COND_DIR}/verified/{{study_winds}}/all.txt",
        log:
            f"{COND_DIR}/logs/verify_wind/{{study_winds}}/all.log",
        params:
            data_dir=lambda w, input: os.path.dirname(input.index),
        shell:
            "windswarm verify {params.data_dir:q} > {output:q} 2> {log:q}"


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
        # as training_inputs: a shipped checkpoint needs no winds, so it is not retrained
        lambda w: (
            []
            if Path(
                f"{CKPT}/conditions/{w.condition}/{w.model}/seed{w.seed}.pt"
            ).is_file()
            else [
                f"{COND_DIR}/{w.condition}/profile.yaml",
                f"{COND_WINDS[w.condition]}/index.csv",
                *COND.verified(w.condition, TRAIN_IDS),
            ]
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
        lambda w: [
            ancient(f"{COND_WINDS[w.condition]}/index.csv"),
            *COND.verified(w.condition, TEST_IDS),
        ],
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
        lambda w: [
            ancient(f"{COND_WINDS[w.condition]}/index.csv"),
            *COND.verified(w.condition, TEST_IDS),
        ],
        profile=f"{COND_DIR}/{{condition}}/profile.yaml",
    output:
        nc=f"{COND_DIR}/{{condition}}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_condition/{{condition}}__{{controller}}.log",
    shell:
        "windswarm evaluate --config {input.profile:q} --method {wildcards.controller}"
        " --out {output.nc:q} > {log:q} 2>&1"


rule evaluate_condition_baselines:
    # the section-1 baselines in a condition's winds, constants as chosen on release 2's
    # validation fields (committed choices.csv), at the condition's noise level
    input:
        lambda w: [
            ancient(f"{COND_WINDS[w.condition]}/index.csv"),
            *COND.verified(w.condition, TEST_IDS),
        ],
        profile=f"{COND_DIR}/{{condition}}/profile.yaml",
        choices=f"{BASELINE_DIR}/choices.csv",
    output:
        nc=f"{COND_DIR}/{{condition}}/eval/baselines/{{row}}.nc",
    log:
        f"{COND_DIR}/{{condition}}/logs/evaluate_baselines/{{row}}.log",
    wildcard_constraints:
        row="|".join(ESTIMATOR_ROWS),
    params:
        level=lambda w: COND.baseline_level(w.condition),
        folder=lambda w, output: os.path.dirname(output.nc),
    shell:
        "python -m windswarm.evaluation.baselines evaluate --config {input.profile:q}"
        " --choices {input.choices:q} --noise {params.level} --rows {wildcards.row}"
        " --out-dir {params.folder:q} > {log:q} 2>&1"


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
        winds=" ".join(COND.study_winds),
        stem="figures/conditions_table",
    shell:
        "windswarm conditions-table --study {input.study:q} --record {params.records:q}"
        " --study-winds {params.winds} --out {params.stem:q} > {log:q} 2>&1"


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


# ---- compact per-episode results (windswarm export-results): one folder per condition,
# as each is its own protocol (its winds, its noise, its robots)
rule export_condition:
    input:
        lambda w: sorted({r.split(":", 2)[2] for r in COND.export_records(w.condition)}),
    output:
        expand(
            f"{STUDY_COMPACT}/conditions/{{{{condition}}}}/{{file}}",
            file=COMPACT_FILES + ["compensation_magnitude.csv"],
        ),
    log:
        f"{RESULTS}/logs/export_condition/{{condition}}.log",
    params:
        records=lambda w: COND.export_records(w.condition),
        robots=lambda w: COND.robots(w.condition),
        folder=lambda w, output: os.path.dirname(output[0]),
    shell:
        "windswarm export-results --record {params.records:q} --record-keys condition method"
        " --robots {params.robots} --variables position_error compensation_magnitude"
        " --out-dir {params.folder:q} > {log:q} 2>&1"


rule export_budget:
    input:
        BUDGET.results(),
    output:
        expand(
            f"{STUDY_COMPACT}/budget/{{file}}",
            file=COMPACT_FILES + ["compensation_magnitude.csv"],
        ),
    log:
        f"{RESULTS}/logs/export_budget.log",
    params:
        records=BUDGET.record_args(),
        folder=lambda w, output: os.path.dirname(output[0]),
    shell:
        "windswarm export-results --record {params.records:q} --record-keys method multiple"
        " --variables position_error compensation_magnitude --out-dir {params.folder:q}"
        " > {log:q} 2>&1"


rule study_runs:
    # every evaluation record the studies' tables read
    input:
        STUDIES_PLAN.results(),
