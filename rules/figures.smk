# ---- figures of the evaluation (paper Figs. 4-8) and the ablation table
#
# The ablation's rows beyond the paper: the tuned estimators (rules/evaluate.smk
# evaluate_baselines) and the drag predictors (rules/anticipation.smk) at the paper's noise.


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
        "windswarm plot-position-velocity-error --results {input:q} --out {output.pdf:q} > {log:q} 2>&1"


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
        "windswarm plot-control-signal --results {input:q} --out {output.pdf:q} > {log:q} 2>&1"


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
        "windswarm plot-sensitivity-k --results {input:q} --out {output.pdf:q} > {log:q} 2>&1"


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
        "windswarm plot-sensitivity-formation --results {input:q} --out {output.pdf:q} > {log:q} 2>&1"


rule plot_ablation:
    # the rows of the table: with the paper's noise, the tuned estimators and the drag
    # predictors (PREDICTOR_ABLATION, rules/anticipation.smk) too
    input:
        lambda w: ABLATION_TABLE + PREDICTOR_ABLATION,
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
        "windswarm plot-ablation --results {input:q} --out {output.pdf:q} > {log:q} 2>&1"


rule make_ablation_table:
    input:
        lambda w: ABLATION_TABLE + PREDICTOR_ABLATION,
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
        "windswarm ablation-table --results {input:q} --out-dir figures > {log:q} 2>&1"


rule make_baselines_table:
    # the classical baselines at three noise levels (windswarm.evaluation.baselines)
    input:
        nc=baseline_results(),
        choices=f"{BASELINE_DIR}/choices.csv",
    output:
        md=report(
            "figures/baselines_table.md",
            caption="../report/baselines_table.rst",
            category="5 Beyond the paper",
            subcategory="classical baselines",
            labels={"result": "baselines table (Markdown)", "paper": "-"},
        ),
        csv=report(
            "figures/baselines_table.csv",
            caption="../report/baselines_table.rst",
            category="5 Beyond the paper",
            subcategory="classical baselines",
            labels={"result": "baselines table (CSV, both CI ends)", "paper": "-"},
        ),
        episodes=f"{RESULTS}/baselines/test_episodes.csv",
    log:
        f"{RESULTS}/logs/make_baselines_table.log",
    shell:
        "python -m windswarm.evaluation.baselines table --results {input.nc:q}"
        " --choices {input.choices:q} --out-dir figures --episodes {output.episodes:q}"
        " > {log:q} 2>&1"


rule plot_noise_sweep:
    input:
        "figures/baselines_table.csv",
    output:
        pdf="figures/noise_sweep.pdf",
        png=report(
            "figures/noise_sweep.png",
            caption="../report/noise_sweep.rst",
            category="5 Beyond the paper",
            subcategory="classical baselines",
            labels={"result": "error against sensor noise", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_noise_sweep.log",
    shell:
        "python -m windswarm.plots.noise_sweep --table {input:q} --out {output.pdf:q} > {log:q} 2>&1"


rule plot_residual_ratio:
    # from the committed validation sweep: no simulation
    input:
        f"{BASELINE_DIR}/sweep.csv",
    output:
        pdf="figures/residual_ratio.pdf",
        png=report(
            "figures/residual_ratio.png",
            caption="../report/residual_ratio.rst",
            category="5 Beyond the paper",
            subcategory="classical baselines",
            labels={"result": "residual feedback against 1 / (1 + g)", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_residual_ratio.log",
    shell:
        "python -m windswarm.plots.residual_ratio --sweep {input:q} --out {output.pdf:q} > {log:q} 2>&1"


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
        "windswarm plot-wind-spectra --wind {input.nc:q} --out {output:q} > {log:q} 2>&1"
