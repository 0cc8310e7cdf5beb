# ---- figures of the evaluation (paper Figs. 4-8) and the ablation table


rule plot_position_velocity_error:
    input:
        EXPERIMENT_1,
    output:
        pdf="figures/position_velocity_error.pdf",
        png="figures/position_velocity_error.png",
    log:
        f"{RESULTS}/logs/plot_position_velocity_error.log",
    shell:
        "windswarm plot-position-velocity-error --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_control_signal:
    input:
        EXPERIMENT_1,
    output:
        pdf="figures/control_signal.pdf",
        png="figures/control_signal.png",
    log:
        f"{RESULTS}/logs/plot_control_signal.log",
    shell:
        "windswarm plot-control-signal --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_sensitivity_k:
    input:
        expand(
            f"{RESULTS}/eval/sensitivity_k/k{{k}}/seed{{seed}}.nc",
            k=EVAL["k_values"],
            seed=SENS_SEEDS,
        ),
    output:
        pdf="figures/sensitivity_k.pdf",
        png="figures/sensitivity_k.png",
    log:
        f"{RESULTS}/logs/plot_sensitivity_k.log",
    shell:
        "windswarm plot-sensitivity-k --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_sensitivity_formation:
    input:
        expand(
            f"{RESULTS}/eval/sensitivity_n/train{{ntrain}}/test{{ntest}}/seed{{seed}}.nc",
            ntrain=EVAL["n_values"],
            ntest=EVAL["n_values"],
            seed=SENS_SEEDS,
        ),
    output:
        pdf="figures/sensitivity_formation.pdf",
        png="figures/sensitivity_formation.png",
    log:
        f"{RESULTS}/logs/plot_sensitivity_formation.log",
    shell:
        "windswarm plot-sensitivity-formation --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_ablation:
    input:
        ABLATION,
    output:
        pdf="figures/ablation.pdf",
        png="figures/ablation.png",
    log:
        f"{RESULTS}/logs/plot_ablation.log",
    shell:
        "windswarm plot-ablation --results {input} --out {output.pdf} > {log} 2>&1"


rule make_ablation_table:
    input:
        ABLATION,
    output:
        tex="figures/ablation_table.tex",
        md="figures/ablation_table.md",
        csv="figures/ablation_table.csv",
        comparison="figures/paper_comparison.md",
    log:
        f"{RESULTS}/logs/make_ablation_table.log",
    shell:
        "windswarm ablation-table --results {input} --out-dir figures > {log} 2>&1"
