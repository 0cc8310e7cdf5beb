# Configuration, paths and input functions shared by every stage.
from pathlib import Path

from windswarm.config import CONFIG_DIR, ConfigError, load_config, validate_config
from windswarm.swarm.config import BUILTIN_CONTROLLERS
from windswarm.wind.config import WindConfig

# The profile is config/default.yaml unless --configfile names another; it is validated
# against config/schema/ before any rule is planned, so a mistyped key stops here.
if config:
    PROFILE = (
        str(workflow.overwrite_configfiles[-1])
        if workflow.overwrite_configfiles
        else ""
    )
    config.update(validate_config(dict(config), source=PROFILE or "--config"))
else:
    PROFILE = str(CONFIG_DIR / "default.yaml")
    if CONFIG_DIR.is_relative_to(Path.cwd()):
        PROFILE = str(CONFIG_DIR.relative_to(Path.cwd()) / "default.yaml")
    config.update(load_config(PROFILE))
if not PROFILE:
    raise ConfigError("pass the profile with --configfile config/<profile>.yaml")

WIND = WindConfig(**{"seed": config["seed"], **config["wind"]})
WIND_DIR = config["wind_dir"]
RESULTS = config["results_dir"]
FIELD_IDS = [f"{i:03d}" for i in range(WIND.n_fields)]
TEST_IDS = [f"{i:03d}" for i in WIND.test_ids()]


wildcard_constraints:
    id=r"\d{3}",


TRAIN_IDS = [i for i in FIELD_IDS if i not in TEST_IDS]
# a committed index.csv (the default profile's) is the reference the files must match
RECORDED_INDEX = Path(WIND_DIR, "index.csv").is_file()


def wind_files(ids=FIELD_IDS):
    return [f"{WIND_DIR}/wind_{i}.nc" for i in ids]


def verified_winds(ids):
    """Markers of fields verified against the recorded index (inputs of later stages)."""
    return [f"{RESULTS}/verified/wind_{i}.ok" for i in ids]


# ---- what is trained and evaluated
CKPT = config["checkpoint_dir"]
EVAL = config["evaluation"]
WORKFLOW = config["workflow"]
PAPER_LEARNED = ["mlp_base", "mlp_wider", "mlp_deeper", "no_relpos", "full"]
BEYOND = list(WORKFLOW["extra_models"])
CLASSICAL = list(EVAL["classical"])
TRAIN_SEEDS = list(WORKFLOW["train_seeds"])
EXTRA_SEEDS = list(WORKFLOW["extra_seeds"])
SENS_SEEDS = list(WORKFLOW["sensitivity_seeds"])


wildcard_constraints:
    model="|".join(PAPER_LEARNED + BEYOND),
    controller="|".join(BUILTIN_CONTROLLERS),
    level="paper|mid|as_run",  # noise levels of the baselines (BASELINE_LEVELS)
    seed=r"\d+",
    k=r"\d+",
    ntrain=r"\d+",
    ntest=r"\d+",
    value=r"\d+",


def training_inputs(checkpoint, profile=None):
    """The training winds (after ``profile``, a study's, first), unless ``checkpoint`` (a
    shipped one) is already there.

    An existing checkpoint gets no inputs, so no regenerated wind or study profile makes
    Snakemake retrain it; delete the checkpoint to train it again.
    """

    def inputs(wildcards):
        if Path(checkpoint.format(**wildcards)).is_file():
            return []
        first = [profile.format(**wildcards)] if profile else []
        return first + [f"{WIND_DIR}/index.csv"] + verified_winds(TRAIN_IDS)

    return inputs


def seeds_of(model):
    return TRAIN_SEEDS if model in PAPER_LEARNED else EXTRA_SEEDS


def eval_winds():
    return [ancient(f"{WIND_DIR}/index.csv")] + verified_winds(TEST_IDS)


def validation_winds():
    # the validation fields are train fields drawn at run time (train.val_fields)
    return [ancient(f"{WIND_DIR}/index.csv")] + verified_winds(TRAIN_IDS)


def sensitivity_checkpoint(kind, value, seed):
    """The protocol's own model (k = 12, n = 25) is the ablation's full model."""
    default = EVAL["k"] if kind == "k" else EVAL["n"]
    name = "full" if int(value) == default else f"full_{kind}{value}"
    return f"{CKPT}/{name}/seed{seed}.pt"


def learned_results(models):
    return [f"{RESULTS}/eval/{m}/seed{s}.nc" for m in models for s in seeds_of(m)]


def classical_results(controllers=None):
    return [f"{RESULTS}/eval/classical/{c}.nc" for c in controllers or CLASSICAL]


def learned_curves():
    models = PAPER_LEARNED + BEYOND
    return [f"{CKPT}/{m}/seed{s}.curves.csv" for m in models for s in seeds_of(m)]


def sensitivity_checkpoints():
    ks = [
        sensitivity_checkpoint("k", k, s) for k in EVAL["k_values"] for s in SENS_SEEDS
    ]
    ns = [
        sensitivity_checkpoint("n", n, s) for n in EVAL["n_values"] for s in SENS_SEEDS
    ]
    return sorted(set(ks + ns))


def all_checkpoints():
    ablation = [
        f"{CKPT}/{m}/seed{s}.pt" for m in PAPER_LEARNED + BEYOND for s in seeds_of(m)
    ]
    return sorted(set(ablation + sensitivity_checkpoints()))


# a checkpoint folder with a reference (the default profile's, committed) is checked against it
RECORDED_REFERENCE = Path(CKPT, "reference_eval.json").is_file()
EXPERIMENT_1 = learned_results(["full"]) + classical_results(["tracking"])
ABLATION = learned_results(PAPER_LEARNED + BEYOND) + classical_results()

# ---- the classical baselines (windswarm.evaluation.baselines): their constants are chosen
# on the validation fields and committed, as a shipped checkpoint is; rows and levels as
# baselines.ROW_NAMES and NOISE_LEVELS (tests/evaluation/test_baselines.py checks)
BASELINE_DIR = CONFIG_DIR.parent / "runs" / "default" / "results" / "baselines"
if BASELINE_DIR.is_relative_to(Path.cwd()):
    BASELINE_DIR = BASELINE_DIR.relative_to(Path.cwd())
BASELINE_LEVELS = ["paper", "mid", "as_run"]
BASELINE_ROWS = [
    "tracking",
    "oracle",
    "observer",
    "residual",
    "decoded_tracking_reward",
]
BASELINE_ROWS += ["decoded_tracking_position", "extrapolating", "lowpass_observer"]
BASELINE_ROWS += ["fused_observer"]
ESTIMATOR_ROWS = BASELINE_ROWS[3:]


def baseline_results(levels=BASELINE_LEVELS, rows=BASELINE_ROWS):
    return [f"{RESULTS}/eval/baselines/{lv}/{r}.nc" for lv in levels for r in rows]


# the tuned estimators join the ablation table when the profile runs the paper's noise
NOISE = tuple(
    config["swarm"][f"noise_{q}"] for q in ("position", "velocity", "pressure")
)
ABLATION_TABLE = ABLATION + (
    baseline_results(["paper"], ESTIMATOR_ROWS) if NOISE == (0.001, 0.001, 0.1) else []
)


def get_final_output():
    return [
        f"{WIND_DIR}/index.csv",
        f"{RESULTS}/wind_verified.txt",
        *([f"{RESULTS}/wind_index_checked.txt"] if RECORDED_INDEX else []),
        "figures/re_evolution.pdf",
        "figures/wind_snapshots.pdf",
        "figures/wind_spectra.pdf",
        "figures/scenario.pdf",
        "figures/training_curves.pdf",
        "figures/position_velocity_error.pdf",
        "figures/control_signal.pdf",
        "figures/sensitivity_k.pdf",
        "figures/sensitivity_formation.pdf",
        "figures/ablation.pdf",
        "figures/ablation_table.md",
        # the classical baselines at three noise levels (about 6 min of one core)
        "figures/baselines_table.md",
        "figures/noise_sweep.pdf",
        "figures/residual_ratio.pdf",
        # compact per-episode results of the k sweep, the formation sweep and the effort
        *COMPACT_OUTPUTS,
        # a committed reference is compared with, never rewritten (rules/evaluate.smk)
        *(
            [f"{RESULTS}/reference_check.md"]
            if RECORDED_REFERENCE
            else [f"{CKPT}/SHA256SUMS"]
        ),
    ]
