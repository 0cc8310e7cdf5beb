# ---- training: SAC agents (windswarm.training), one checkpoint per model and seed
#
# A checkpoint that exists (a shipped one) has no inputs: it is never retrained because
# the winds it was trained on were regenerated later. Delete it to train it again. If the
# profile's train section has changed since, windswarm evaluate refuses it, naming the
# keys (docs/faults.md): retrain with snakemake --forcerun train_agent train_sensitivity.
# A killed job, rerun, resumes from <name>.resume.pt, which holds its curve rows too.


rule train_agent:
    input:
        training_inputs(f"{CKPT}/{{model}}/seed{{seed}}.pt"),
    output:
        pt=f"{CKPT}/{{model}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/{{model}}/seed{{seed}}.json",
        curves=f"{CKPT}/{{model}}/seed{{seed}}.curves.csv",
    log:
        f"{RESULTS}/logs/train_agent/{{model}}__seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_agent/{{model}}__seed{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        config=PROFILE,
    shell:
        "windswarm train --config {params.config:q} --model {wildcards.model}"
        " --seed {wildcards.seed} --out {output.pt:q} --curves {output.curves:q} --threads {threads}"
        " > {log:q} 2>&1"


rule train_sensitivity:
    # the full model trained with another neighbourhood (k) or team size (n)
    input:
        training_inputs(f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.pt"),
    output:
        pt=f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.json",
        curves=f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.curves.csv",
    log:
        f"{RESULTS}/logs/train_sensitivity/full_{{team}}{{value}}__seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_sensitivity/full_{{team}}{{value}}__seed{{seed}}.tsv"
    wildcard_constraints:
        team="k|n",
    # the n = 64..100 trainings take 2-3x an ablation model: starting them first keeps both
    # cores busy to the end (the clean-clone run ended with 14 min of n = 81 alone)
    priority: 1
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    params:
        config=PROFILE,
    shell:
        "windswarm train --config {params.config:q} --model full --{wildcards.team} {wildcards.value}"
        " --seed {wildcards.seed} --out {output.pt:q} --curves {output.curves:q} --threads {threads}"
        " > {log:q} 2>&1"


rule plot_training_curves:
    input:
        learned_curves(),
    output:
        report(
            "figures/training_curves.pdf",
            caption="../report/training_curves.rst",
            category="5 Beyond the paper",
            subcategory="training",
            labels={"result": "training curves", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_training_curves.log",
    shell:
        "windswarm plot-training-curves --curves {input:q} --out {output:q} > {log:q} 2>&1"
