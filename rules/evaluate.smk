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
        "windswarm evaluate --config {params.config} --method {wildcards.model}"
        " --checkpoint {input.ckpt} --out {output.nc} > {log} 2>&1"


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
        "windswarm evaluate --config {params.config} --method {wildcards.controller}"
        " --out {output.nc} > {log} 2>&1"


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
        "windswarm evaluate --config {params.config} --method full --checkpoint {input.ckpt}"
        " --k {wildcards.k} --name k{wildcards.k} --variables position_error"
        " --out {output.nc} > {log} 2>&1"


rule evaluate_sensitivity_n:
    input:
        eval_winds(),
        ckpt=lambda w: sensitivity_checkpoint("n", w.ntrain, w.seed),
    output:
        nc=f"{RESULTS}/eval/sensitivity_n/train{{ntrain}}/test{{ntest}}/seed{{seed}}.nc",
    log:
        f"{RESULTS}/logs/evaluate_sensitivity_n/train{{ntrain}}_test{{ntest}}__seed{{seed}}.log",
    params:
        config=PROFILE,
    shell:
        "windswarm evaluate --config {params.config} --method full --checkpoint {input.ckpt}"
        " --n {wildcards.ntest} --name train{wildcards.ntrain}_test{wildcards.ntest}"
        " --variables position_error --out {output.nc} > {log} 2>&1"


rule ship_checkpoints:
    # SHA256SUMS of every checkpoint, and per-episode reference numbers of the ablation's
    input:
        ckpts=all_checkpoints(),
        evals=learned_results(PAPER_LEARNED + BEYOND),
    output:
        sums=f"{CKPT}/SHA256SUMS",
        reference=f"{CKPT}/reference_eval.json",
    log:
        f"{RESULTS}/logs/ship_checkpoints.log",
    params:
        folder=lambda w, output: os.path.dirname(output.sums),
    shell:
        "windswarm ship-checkpoints --checkpoint-dir {params.folder} --results {input.evals}"
        " > {log} 2>&1"
