# ---- studies: conditions (ours -> the authors' as-run, one factor at a time) and budget
#
# Each run of a study is a profile (windswarm study-profile: the running profile with the
# study's keys changed) that the usual train and evaluate commands run. Checkpoints that
# exist (shipped ones) are not retrained, as in rules/train.smk.
from windswarm.studies.profiles import load_study

STUDIES = list(WORKFLOW["studies"])


def study_file(name):
    path = CONFIG_DIR / "studies" / f"{name}.yaml"
    return str(
        path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path
    )


COND = load_study(study_file("conditions"))
BUDGET = load_study(study_file("budget"))
COND_DIR = f"{RESULTS}/studies/conditions"
BUDGET_DIR = f"{RESULTS}/studies/budget"


wildcard_constraints:
    condition="|".join(COND["conditions"]),


COMMON = COND.get("set", {})  # the keys every condition changes, 'ours' included
BASELINE = "ours"


def _changes(condition):
    """The keys ``condition`` changes beyond the study's common ones."""
    return COND["conditions"][condition].get("set", {})


def condition_models(condition):
    return COND["conditions"][condition].get("models", COND["models"])


def skipped(condition, method):
    return method in COND["conditions"][condition].get("skip", [])


def _touches_simulator(changes):
    return any(k.split(".")[0] in ("swarm", "evaluation") for k in changes)


def served_by(condition, method, learned=True):
    """The condition whose run of ``method`` ``condition`` scores; None: the main pipeline's.

    A condition without keys of its own (or a model it does not apply to) scores the
    baseline's runs, and a controller the baseline's unless the condition changes the
    simulator; the baseline is the main pipeline's run when the study has no common keys.
    """
    own = _changes(condition)
    if learned:
        if not own or method not in condition_models(condition):
            condition = BASELINE
        baseline_is_main = not COMMON
    else:
        if not _touches_simulator(own):
            condition = BASELINE
        baseline_is_main = not _touches_simulator(COMMON)
    return None if condition == BASELINE and baseline_is_main else condition


def trains_models(condition):
    """Whether ``condition`` trains models of its own (into checkpoints/conditions/...)."""
    return any(
        served_by(condition, m) == condition for m in condition_models(condition)
    )


def condition_result(condition, method, seed=None):
    """Evaluation record of ``method`` (a seed: a learned model) under ``condition``."""
    source = served_by(condition, method, learned=seed is not None)
    folder = f"{RESULTS}/eval" if source is None else f"{COND_DIR}/{source}/eval"
    if seed is None:
        return f"{folder}/classical/{method}.nc"
    return f"{folder}/{method}/seed{seed}.nc"


def conditions_results():
    return sorted(
        {
            condition_result(c, m, s)
            for c in COND["conditions"]
            for m in COND["models"]
            for s in COND["seeds"]
            if not skipped(c, m)
        }
        | {
            condition_result(c, m)
            for c in COND["conditions"]
            for m in COND["controllers"]
        }
    )


rule study_profile_condition:
    input:
        base=PROFILE,
        study=study_file("conditions"),
    output:
        f"{COND_DIR}/{{condition}}/profile.yaml",
    shell:
        "windswarm study-profile --base {input.base} --study {input.study}"
        " --condition {wildcards.condition} --out {output} > /dev/null"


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
        "windswarm train --config {input[0]} --model {wildcards.model}"
        " --seed {wildcards.seed} --out {output.pt} --curves {output.curves} --threads {threads}"
        " > {log} 2>&1"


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
        "windswarm evaluate --config {input.profile} --method {wildcards.model}"
        " --checkpoint {input.ckpt} --out {output.nc} > {log} 2>&1"


rule evaluate_condition_classical:
    input:
        eval_winds(),
        profile=f"{COND_DIR}/{{condition}}/profile.yaml",
    output:
        nc=f"{COND_DIR}/{{condition}}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_condition/{{condition}}__{{controller}}.log",
    shell:
        "windswarm evaluate --config {input.profile} --method {wildcards.controller}"
        " --out {output.nc} > {log} 2>&1"


def validation_winds():
    # the validation fields are train fields drawn at run time (train.val_fields)
    return [ancient(f"{WIND_DIR}/index.csv")] + verified_winds(TRAIN_IDS)


# ---- budget: one run per model and seed to its largest multiple, snapshots on the way
BUDGET_STEPS = int(config["train"]["total_timesteps"])


def budget_multiples(model):
    top = BUDGET["runs"][model]["up_to"]
    return [m for m in BUDGET["multiples"] if m <= top]


def budget_checkpoint(model, seed, multiple):
    """The run's final checkpoint at its top multiple, a snapshot below it."""
    stem = f"{CKPT}/budget/{model}/seed{seed}"
    if multiple == BUDGET["runs"][model]["up_to"]:
        return f"{stem}.pt"
    return f"{stem}.step{multiple * BUDGET_STEPS}.pt"


def budget_results():
    results = [
        f"{BUDGET_DIR}/eval/{m}/x{x}/seed{s}.nc"
        for m, run in BUDGET["runs"].items()
        for s in run["seeds"]
        for x in budget_multiples(m)
    ]
    classical = [f"{BUDGET_DIR}/eval/classical/{c}.nc" for c in BUDGET["controllers"]]
    return results + classical


rule study_profile_budget:
    input:
        base=PROFILE,
        study=study_file("budget"),
    output:
        f"{BUDGET_DIR}/{{model}}/profile.yaml",
    shell:
        "windswarm study-profile --base {input.base} --study {input.study}"
        " --model {wildcards.model} --out {output} > /dev/null"


for _model, _run in BUDGET["runs"].items():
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
            snapshots=[
                f"{CKPT}/budget/{_model}/seed{{seed}}.step{m * BUDGET_STEPS}.pt"
                for m in budget_multiples(_model)[:-1]
            ],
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
            "windswarm train --config {input[0]} --model {params.model}"
            " --seed {wildcards.seed} --out {output.pt} --curves {output.curves}"
            " --threads {threads} > {log} 2>&1"


rule evaluate_budget:
    input:
        validation_winds(),
        profile=f"{BUDGET_DIR}/{{model}}/profile.yaml",
        ckpt=lambda w: budget_checkpoint(w.model, w.seed, int(w.multiple)),
    output:
        nc=f"{BUDGET_DIR}/eval/{{model}}/x{{multiple}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_budget/{{model}}__x{{multiple}}__seed{{seed}}.log",
    wildcard_constraints:
        multiple=r"\d+",
    shell:
        "windswarm evaluate --config {input.profile} --method {wildcards.model}"
        " --checkpoint {input.ckpt} --name x{wildcards.multiple} --out {output.nc} > {log} 2>&1"


rule evaluate_budget_classical:
    input:
        validation_winds(),
        profile=f"{BUDGET_DIR}/{next(iter(BUDGET['runs']))}/profile.yaml",
    output:
        nc=f"{BUDGET_DIR}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_budget/{{controller}}.log",
    shell:
        "windswarm evaluate --config {input.profile} --method {wildcards.controller}"
        " --out {output.nc} > {log} 2>&1"


def conditions_records():
    learned = [
        (c, m, condition_result(c, m, s))
        for c in COND["conditions"]
        for m in COND["models"]
        for s in COND["seeds"]
        if not skipped(c, m)
    ]
    classical = [
        (c, m, condition_result(c, m))
        for c in COND["conditions"]
        for m in COND["controllers"]
    ]
    return [f"{c}:{m}:{path}" for c, m, path in learned + classical]


def budget_records():
    learned = [
        f"{m}:{x}:{BUDGET_DIR}/eval/{m}/x{x}/seed{s}.nc"
        for m, run in BUDGET["runs"].items()
        for s in run["seeds"]
        for x in budget_multiples(m)
    ]
    classical = [
        f"{c}:0:{BUDGET_DIR}/eval/classical/{c}.nc" for c in BUDGET["controllers"]
    ]
    return learned + classical


rule make_conditions_table:
    input:
        conditions_results(),
        study=study_file("conditions"),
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
        records=conditions_records(),
    shell:
        "windswarm conditions-table --study {input.study} --record {params.records}"
        " --out figures/conditions_table > {log} 2>&1"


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
        "windswarm plot-conditions --table {input} --out {output} > {log} 2>&1"


rule make_budget_table:
    input:
        budget_results(),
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
        records=budget_records(),
    shell:
        "windswarm budget-table --record {params.records} --out figures/budget_table"
        " > {log} 2>&1"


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
        "windswarm plot-budget --table {input} --out {output} > {log} 2>&1"


def study_learned_results():
    """Evaluations of the studies' own checkpoints (the committed reference covers them)."""
    out = []
    if "conditions" in STUDIES:
        out += [r for r in conditions_results() if r.startswith(f"{COND_DIR}/")]
    if "budget" in STUDIES:
        out += budget_results()
    return sorted(set(r for r in out if "/classical/" not in r))


def study_checkpoints():
    """The studies' checkpoints, snapshots included."""
    out = []
    if "conditions" in STUDIES:
        out += [
            f"{CKPT}/conditions/{c}/{m}/seed{s}.pt"
            for c in COND["conditions"]
            if trains_models(c)
            for m in condition_models(c)
            if not skipped(c, m)
            for s in COND["seeds"]
        ]
    if "budget" in STUDIES:
        out += [
            budget_checkpoint(m, s, x)
            for m, run in BUDGET["runs"].items()
            for s in run["seeds"]
            for x in budget_multiples(m)
        ]
    return out


def studies_output():
    """The studies' figures and tables that the `studies` target builds (workflow.studies),
    and their fresh evaluations checked against the committed reference."""
    out = {
        "conditions": ["figures/conditions.pdf", "figures/conditions_table.md"],
        "budget": ["figures/budget.pdf", "figures/budget_table.md"],
    }
    paths = [path for study in STUDIES for path in out[study]]
    if RECORDED_REFERENCE and STUDIES:
        paths.append(f"{RESULTS}/reference_check_studies.md")
    return paths


rule study_runs:
    # every evaluation record the studies' tables read
    input:
        conditions_results() if "conditions" in STUDIES else [],
        budget_results() if "budget" in STUDIES else [],
