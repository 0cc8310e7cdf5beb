# ---- evaluation: the frozen protocol (windswarm.evaluation), learned and classical methods
rule evaluate_agent:
    input:
        eval_winds(),
        ckpt=f"{CKPT}/{{model}}/seed{{seed}}.pt",
    output:
        nc=f"{RESULTS}/eval/{{model}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_agent/{{model}}__seed{{seed}}.log",
    params:
        config=PROFILE,
    shell:
        "windswarm evaluate --config {params.config:q} --method {wildcards.model}"
        " --checkpoint {input.ckpt:q} --out {output.nc:q} > {log:q} 2>&1"


rule evaluate_classical:
    input:
        eval_winds(),
    output:
        nc=f"{RESULTS}/eval/classical/{{controller}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_classical/{{controller}}.log",
    params:
        config=PROFILE,
    shell:
        "windswarm evaluate --config {params.config:q} --method {wildcards.controller}"
        " --out {output.nc:q} > {log:q} 2>&1"


rule evaluate_baselines:
    # the classical baselines at one noise level, on the test fields, with the constants
    # chosen on the validation fields (committed choices.csv; `python -m
    # windswarm.evaluation.baselines tune` remakes it): 9 rows, about 2 min of one core
    input:
        eval_winds(),
        choices=f"{BASELINE_DIR}/choices.csv",
    output:
        nc=expand(
            f"{RESULTS}/eval/baselines/{{{{level}}}}/{{row}}.nc", row=BASELINE_ROWS
        ),
    log:
        f"{RESULTS}/logs/evaluate_baselines/{{level}}.log",
    params:
        config=PROFILE,
        folder=lambda w, output: os.path.dirname(output.nc[0]),
    shell:
        "python -m windswarm.evaluation.baselines evaluate --config {params.config:q}"
        " --choices {input.choices:q} --noise {wildcards.level} --out-dir {params.folder:q}"
        " > {log:q} 2>&1"


rule evaluate_sensitivity_k:
    input:
        eval_winds(),
        ckpt=lambda w: sensitivity_checkpoint("k", w.k, w.seed),
    output:
        nc=f"{RESULTS}/eval/sensitivity_k/k{{k}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_sensitivity_k/k{{k}}__seed{{seed}}.log",
    params:
        config=PROFILE,
    shell:
        "windswarm evaluate --config {params.config:q} --method full --checkpoint {input.ckpt:q}"
        " --k {wildcards.k} --name k{wildcards.k} --variables position_error"
        " --out {output.nc:q} > {log:q} 2>&1"


rule evaluate_sensitivity_n:
    # one job per trained team size evaluates it at every test size: one process loads
    # the winds once (64 jobs of 17 s, most of it start-up, became 8)
    input:
        eval_winds(),
        ckpt=lambda w: sensitivity_checkpoint("n", w.ntrain, w.seed),
    output:
        nc=expand(
            f"{RESULTS}/eval/sensitivity_n/train{{{{ntrain}}}}/test{{ntest}}/seed{{{{seed}}}}.nc",
            ntest=EVAL["n_values"],
        ),
    log:
        f"{RESULTS}/logs/evaluate_sensitivity_n/train{{ntrain}}__seed{{seed}}.log",
    params:
        config=PROFILE,
        n=" ".join(str(n) for n in EVAL["n_values"]),
        names=lambda w: " ".join(f"train{w.ntrain}_test{n}" for n in EVAL["n_values"]),
    shell:
        "windswarm evaluate --config {params.config:q} --method full --checkpoint {input.ckpt:q}"
        " --n {params.n} --name {params.names} --variables position_error"
        " --out {output.nc:q} > {log:q} 2>&1"


CHECK_REFERENCE = (
    "windswarm check-reference --checkpoint-dir {params.folder:q} --results {input.evals:q}"
    " {params.scope} --report {output.report:q} 2>&1 | tee {log:q}"
)
STUDY_FOLDERS = "conditions/ budget/"  # the studies' checkpoints, under checkpoint_dir


rule check_reference:
    # fresh evaluations of the shipped checkpoints against the committed reference, within
    # the tolerance of windswarm.evaluation.reference; warns (report + log line), never
    # rewrites the reference (read by the command, not an input: no rule may rebuild it)
    input:
        evals=lambda w: learned_results(PAPER_LEARNED + BEYOND),
    output:
        report=f"{RESULTS}/reference_check.md",
    log:
        f"{RESULTS}/logs/check_reference.log",
    params:
        folder=CKPT,
        scope=f"--exclude {STUDY_FOLDERS}",
    shell:
        CHECK_REFERENCE


rule check_reference_studies:
    # the same for the studies' own checkpoints (the `studies` target)
    input:
        evals=lambda w: study_learned_results(),
    output:
        report=f"{RESULTS}/reference_check_studies.md",
    log:
        f"{RESULTS}/logs/check_reference_studies.log",
    params:
        folder=CKPT,
        scope=f"--only {STUDY_FOLDERS}",
    shell:
        CHECK_REFERENCE


rule first_reference:
    # a checkpoint folder without a reference (a fresh smoke run) gets its first one; a
    # committed reference is only replaced by the explicit new_reference target
    input:
        ckpts=lambda w: all_checkpoints() + study_checkpoints(),
        evals=lambda w: learned_results(PAPER_LEARNED + BEYOND)
        + study_learned_results(),
    output:
        sums=f"{CKPT}/SHA256SUMS",
        reference=f"{CKPT}/reference_eval.json",
    log:
        f"{RESULTS}/logs/first_reference.log",
    params:
        folder=lambda w, output: os.path.dirname(output.sums),
    shell:
        "windswarm ship-checkpoints --write --checkpoint-dir {params.folder:q}"
        " --results {input.evals:q} > {log:q} 2>&1"


rule new_reference:
    # explicit only (snakemake --cores 2 new_reference): replace the committed
    # reference_eval.json and SHA256SUMS with the fresh evaluations
    input:
        ckpts=lambda w: all_checkpoints() + study_checkpoints(),
        evals=lambda w: learned_results(PAPER_LEARNED + BEYOND)
        + study_learned_results(),
    log:
        f"{RESULTS}/logs/new_reference.log",
    params:
        folder=CKPT,
    shell:
        "windswarm ship-checkpoints --write --checkpoint-dir {params.folder:q}"
        " --results {input.evals:q} 2>&1 | tee {log:q}"


# ---- compact per-episode results of the sensitivity studies and the control effort
# (windswarm export-results, as the ablation's runs/default/results/): one line per method,
# seed and episode at the table times, keyed by the study's dimensions
SENSITIVITY_K_RESULTS = expand(
    f"{RESULTS}/eval/sensitivity_k/k{{k}}/seed{{seed}}.nc",
    k=EVAL["k_values"],
    seed=SENS_SEEDS,
)
SENSITIVITY_N_RESULTS = expand(
    f"{RESULTS}/eval/sensitivity_n/train{{ntrain}}/test{{ntest}}/seed{{seed}}.nc",
    ntrain=EVAL["n_values"],
    ntest=EVAL["n_values"],
    seed=SENS_SEEDS,
)
COMPACT = f"{RESULTS}/compact"
COMPACT_FILES = ["protocol.json", "episodes.csv", "position_error.csv", "README.md"]
# the control effort of figures/control_signal.pdf (Experiment 1), N
EFFORT = ["control_magnitude", "tracking_magnitude", "compensation_magnitude"]
EXPORT = (
    "windswarm export-results --results {input:q} --out-dir {params.folder:q}"
    " {params.options} > {log:q} 2>&1"
)


# the targets of `all` (get_final_output in rules/common.smk)
COMPACT_OUTPUTS = [
    f"{COMPACT}/{study}/position_error.csv"
    for study in ("sensitivity_k", "sensitivity_n", "control_signal")
]


rule export_sensitivity_k:
    input:
        SENSITIVITY_K_RESULTS,
    output:
        expand(f"{COMPACT}/sensitivity_k/{{file}}", file=COMPACT_FILES),
    log:
        f"{RESULTS}/logs/export_sensitivity_k.log",
    params:
        folder=f"{COMPACT}/sensitivity_k",
        options="--key-attr train_k=train_k test_k=k",
    shell:
        EXPORT


rule export_sensitivity_n:
    input:
        SENSITIVITY_N_RESULTS,
    output:
        expand(f"{COMPACT}/sensitivity_n/{{file}}", file=COMPACT_FILES),
    log:
        f"{RESULTS}/logs/export_sensitivity_n.log",
    params:
        folder=f"{COMPACT}/sensitivity_n",
        options="--key-attr train_n=train_n test_n=n",
    shell:
        EXPORT


rule export_control_signal:
    input:
        EXPERIMENT_1,
    output:
        expand(
            f"{COMPACT}/control_signal/{{file}}",
            file=COMPACT_FILES + [f"{v}.csv" for v in EFFORT],
        ),
    log:
        f"{RESULTS}/logs/export_control_signal.log",
    params:
        folder=f"{COMPACT}/control_signal",
        options="--variables position_error " + " ".join(EFFORT),
    shell:
        EXPORT
