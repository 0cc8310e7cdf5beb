# ---- figures of the evaluation (paper Figs. 4-8) and the ablation table


rule plot_position_velocity_error:
    input:
        EXPERIMENT_1,
    output:
        pdf="figures/position_velocity_error.pdf",
        png=report(
            "figures/position_velocity_error.png",
            caption="../report/position_velocity_error.rst",
            category="2 Experiment 1: wind compensation",
            subcategory="errors",
            labels={"result": "position and velocity error", "paper": "Fig. 4"},
        ),
    log:
        f"{RESULTS}/logs/plot_position_velocity_error.log",
    shell:
        "windswarm plot-position-velocity-error --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_control_signal:
    input:
        EXPERIMENT_1,
    output:
        pdf="figures/control_signal.pdf",
        png=report(
            "figures/control_signal.png",
            caption="../report/control_signal.rst",
            category="2 Experiment 1: wind compensation",
            subcategory="control effort",
            labels={"result": "control force", "paper": "Fig. 5"},
        ),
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
        png=report(
            "figures/sensitivity_k.png",
            caption="../report/sensitivity_k.rst",
            category="3 Experiment 2: sensitivity",
            subcategory="neighbourhood size k",
            labels={"result": "error over time per k", "paper": "Fig. 6"},
        ),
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
        png=report(
            "figures/sensitivity_formation.png",
            caption="../report/sensitivity_formation.rst",
            category="3 Experiment 2: sensitivity",
            subcategory="formation size n",
            labels={"result": "error, n_train x n_test", "paper": "Fig. 7"},
        ),
    log:
        f"{RESULTS}/logs/plot_sensitivity_formation.log",
    shell:
        "windswarm plot-sensitivity-formation --results {input} --out {output.pdf} > {log} 2>&1"


rule plot_ablation:
    input:
        ABLATION,
    output:
        pdf="figures/ablation.pdf",
        png=report(
            "figures/ablation.png",
            caption="../report/ablation.rst",
            category="4 Experiment 3: ablation",
            subcategory="figure",
            labels={"result": "ablation figure", "paper": "Fig. 8"},
        ),
    log:
        f"{RESULTS}/logs/plot_ablation.log",
    shell:
        "windswarm plot-ablation --results {input} --out {output.pdf} > {log} 2>&1"


rule make_ablation_table:
    input:
        ABLATION,
    output:
        tex="figures/ablation_table.tex",
        md=report(
            "figures/ablation_table.md",
            caption="../report/ablation_table.rst",
            category="4 Experiment 3: ablation",
            subcategory="table",
            labels={"result": "ablation table (Markdown)", "paper": "Table I"},
        ),
        csv=report(
            "figures/ablation_table.csv",
            caption="../report/ablation_table.rst",
            category="4 Experiment 3: ablation",
            subcategory="table",
            labels={
                "result": "ablation table (CSV, both CI ends)",
                "paper": "Table I",
            },
        ),
        comparison=report(
            "figures/paper_comparison.md",
            caption="../report/paper_comparison.rst",
            category="4 Experiment 3: ablation",
            subcategory="comparison with the paper",
            labels={"result": "cells beside the paper, ratios", "paper": "Table I"},
        ),
    log:
        f"{RESULTS}/logs/make_ablation_table.log",
    shell:
        "windswarm ablation-table --results {input} --out-dir figures > {log} 2>&1"


rule plot_wind_spectra:
    input:
        nc=wind_files(TEST_IDS),
        verified=verified_winds(TEST_IDS),
    output:
        report(
            "figures/wind_spectra.pdf",
            caption="../report/wind_spectra.rst",
            category="1 Winds",
            subcategory="dataset",
            labels={"result": "energy spectra E(k)", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_wind_spectra.log",
    shell:
        "windswarm plot-wind-spectra --wind {input.nc} --out {output} > {log} 2>&1"
