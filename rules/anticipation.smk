# ---- anticipation (issue 24): the cooperative drag predictor against the classical estimators
#
# windswarm.studies.drag_predictor plans the study (what each noise level records, the
# settings the shipped checkpoints were trained with) and runs its steps: the supervised
# data (once), one training per predictor and seed, one record job per noise level, the
# table. A checkpoint that exists (a shipped one) has no inputs, as in rules/train.smk: it
# is evaluated, never retrained; delete it to train it again. The paper-noise records of the
# predictors are rows of the ablation table and figure (rules/figures.smk) when the profile
# runs the paper's noise, as the tuned estimators are.
from windswarm.studies import drag_predictor as DRAG_STUDY
from windswarm.swarm.winds import validation_ids

DRAG_DIR = f"{RESULTS}/drag_predictor"
DRAG_DATA = f"{DRAG_DIR}/data.pt"
DRAG_RECORDS = f"{DRAG_DIR}/records"
PREDICTORS = list(DRAG_STUDY.LEARNED)
DRAG_LEVELS = list(DRAG_STUDY.NOISE_LEVELS)
# the validation fields (train.val_fields of the train split, drawn from the profile's seed);
# a profile with too few train fields for them (a test's one-field dataset) plans none
VAL_IDS = (
    [
        f"{i:03d}"
        for i in validation_ids(
            [int(i) for i in TRAIN_IDS], config["train"]["val_fields"], config["seed"]
        )
    ]
    if config["train"]["val_fields"] < len(TRAIN_IDS)
    else []
)

PREDICTOR_CHECKPOINTS = [
    f"{CKPT}/{p}/seed{s}.pt" for p in PREDICTORS for s in TRAIN_SEEDS
]
# the records of one noise level ({level}), as the study names them
LEVEL_RECORDS = [
    str(DRAG_STUDY.record_path(DRAG_RECORDS, "{level}", name, seed))
    for name, seed in DRAG_STUDY.runs(TRAIN_SEEDS)
]

# the ablation's rows (rules/figures.smk): the predictors at the paper's noise, if it is the
# profile's (the other rows run the profile's noise)
PAPER_NOISE = tuple(DRAG_STUDY.NOISE_LEVELS["paper"])
PREDICTOR_ABLATION = [
    str(DRAG_STUDY.record_path(DRAG_RECORDS, "paper", p, s))
    for p in PREDICTORS
    for s in TRAIN_SEEDS
    if NOISE == PAPER_NOISE
]


rule collect_drag_predictor_data:
    # rollouts of the extrapolating observer with the true drag as the label: 24 train
    # episodes (12 train fields) and 10 validation episodes, about 12 min of one core at
    # the default profile (a 140 MB file); shared by every seed and both predictors
    input:
        f"{WIND_DIR}/index.csv",
        verified_winds(TRAIN_IDS),
    output:
        DRAG_DATA,
    log:
        f"{RESULTS}/logs/collect_drag_predictor_data.log",
    params:
        config=PROFILE,
    shell:
        "python -m windswarm.studies.drag_predictor --config {params.config:q}"
        " --collect-data {output:q} > {log:q} 2>&1"


rule train_drag_predictor:
    # supervised, 4 epochs, the epoch of the lowest validation RMSE kept: about 5 min of
    # one core per cooperative checkpoint, 1.5 min without neighbours (default profile)
    input:
        training_inputs(f"{CKPT}/{{predictor}}/seed{{seed}}.pt", DRAG_DATA),
    output:
        pt=f"{CKPT}/{{predictor}}/seed{{seed}}.pt",
        sidecar=f"{CKPT}/{{predictor}}/seed{{seed}}.json",
    log:
        f"{RESULTS}/logs/train_drag_predictor/{{predictor}}__seed{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_drag_predictor/{{predictor}}__seed{{seed}}.tsv"
    wildcard_constraints:
        predictor="|".join(PREDICTORS),
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        config=PROFILE,
        data=DRAG_DATA,
        flags=lambda w: " ".join(DRAG_STUDY.training_flags(w.predictor)),
    shell:
        "python -m windswarm.training.drag_predictor --config {params.config:q}"
        " --seed {wildcards.seed} {params.flags} --data {params.data:q} --out {output.pt:q}"
        " --num-threads {threads} > {log:q} 2>&1"


rule evaluate_drag_predictor:
    # the study's records at one noise level on the test fields: the observer, the
    # extrapolating observer, the oracle and every predictor checkpoint, 9 evaluations,
    # about 6.5 min of one core at the default profile (the paper level is part of `all`)
    input:
        eval_winds(),
        ckpts=PREDICTOR_CHECKPOINTS,
    output:
        nc=LEVEL_RECORDS,
    log:
        f"{RESULTS}/logs/evaluate_drag_predictor/{{level}}.log",
    params:
        config=PROFILE,
        seeds=" ".join(map(str, TRAIN_SEEDS)),
        checkpoints=CKPT,
        records=DRAG_RECORDS,
    shell:
        "python -m windswarm.studies.drag_predictor --config {params.config:q}"
        " --noise {wildcards.level} --seeds {params.seeds} --checkpoints {params.checkpoints:q}"
        " --records {params.records:q} --records-only > {log:q} 2>&1"


rule make_drag_predictor_table:
    # means, paired differences and the share of the gap closed at the three noise levels,
    # from the records (--reuse: nothing is evaluated again; under a minute)
    input:
        nc=[nc.format(level=level) for level in DRAG_LEVELS for nc in LEVEL_RECORDS],
        ckpts=PREDICTOR_CHECKPOINTS,
    output:
        md=report(
            f"{DRAG_DIR}/README.md",
            caption="../report/drag_predictor_table.rst",
            category="5 Beyond the paper",
            subcategory="anticipation",
            labels={"result": "drag predictor vs classical estimators", "paper": "-"},
        ),
        summary=f"{DRAG_DIR}/summary.csv",
        differences=f"{DRAG_DIR}/differences.csv",
        json=f"{DRAG_DIR}/drag_predictor.json",
    log:
        f"{RESULTS}/logs/make_drag_predictor_table.log",
    params:
        config=PROFILE,
        levels=" ".join(DRAG_LEVELS),
        seeds=" ".join(map(str, TRAIN_SEEDS)),
        checkpoints=CKPT,
        records=DRAG_RECORDS,
        folder=DRAG_DIR,
    shell:
        "python -m windswarm.studies.drag_predictor --config {params.config:q}"
        " --noise {params.levels} --seeds {params.seeds} --checkpoints {params.checkpoints:q}"
        " --records {params.records:q} --reuse --out-dir {params.folder:q} > {log:q} 2>&1"


rule plot_anticipation:
    # the drag correlation of two robots against separation and lag, on the validation
    # fields (no simulation: the winds sampled at fixed points), under a minute of one core
    input:
        f"{WIND_DIR}/index.csv",
        verified_winds(VAL_IDS),
    output:
        pdf="figures/anticipation.pdf",
        png=report(
            "figures/anticipation.png",
            caption="../report/anticipation.rst",
            category="5 Beyond the paper",
            subcategory="anticipation",
            labels={
                "result": "drag correlation against separation and lag",
                "paper": "-",
            },
        ),
        csv="figures/anticipation.csv",
        peaks=report(
            "figures/anticipation_peaks.csv",
            caption="../report/anticipation.rst",
            category="5 Beyond the paper",
            subcategory="anticipation",
            labels={"result": "lag of each upwind pair's peak (CSV)", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_anticipation.log",
    params:
        config=PROFILE,
    shell:
        "python -m windswarm.plots.anticipation --config {params.config:q}"
        " --out {output.pdf:q} > {log:q} 2>&1"


rule anticipation:
    # the whole study of issue 24: the table at three noise levels and the correlation
    # figure (snakemake --cores 2 anticipation); the ablation's rows are part of `all`
    input:
        rules.make_drag_predictor_table.output,
        rules.plot_anticipation.output,
