# ---- training: SAC agents (windswarm.training), one checkpoint per model and seed
#
# Inputs are ancient(): shipped checkpoints are never retrained because the winds they
# were trained on were regenerated (and verified) later; delete a checkpoint to retrain.


rule train_agent:
    input:
        ancient(verified_winds(TRAIN_IDS)),
        index=ancient(f"{WIND_DIR}/index.csv"),
    output:
        pt=f"{CKPT}/{{model}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/{{model}}/seed{{seed}}.json",
        curves=f"{RESULTS}/train/{{model}}__seed{{seed}}.csv",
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
        "windswarm train --config {params.config} --model {wildcards.model}"
        " --seed {wildcards.seed} --out {output.pt} --curves {output.curves} --threads {threads}"
        " > {log} 2>&1"


rule train_sensitivity:
    # the full model trained with another neighbourhood (k) or team size (n)
    input:
        ancient(verified_winds(TRAIN_IDS)),
        index=ancient(f"{WIND_DIR}/index.csv"),
    output:
        pt=f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/full_{{team}}{{value}}/seed{{seed}}.json",
        curves=f"{RESULTS}/train/full_{{team}}{{value}}__seed{{seed}}.csv",
    log:
        f"{RESULTS}/logs/train_sensitivity/full_{{team}}{{value}}__seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_sensitivity/full_{{team}}{{value}}__seed{{seed}}.tsv"
    wildcard_constraints:
        team="k|n",
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    params:
        config=PROFILE,
    shell:
        "windswarm train --config {params.config} --model full --{wildcards.team} {wildcards.value}"
        " --seed {wildcards.seed} --out {output.pt} --curves {output.curves} --threads {threads}"
        " > {log} 2>&1"


rule plot_training_curves:
    input:
        learned_curves(),
    output:
        "figures/training_curves.pdf",
    log:
        f"{RESULTS}/logs/plot_training_curves.log",
    shell:
        "windswarm plot-training-curves --curves {input} --out {output} > {log} 2>&1"
