# Workflow profile, loaded by Snakemake for every run of this workflow.
# Jobs rerun when an input is newer than an output (mtime), not when Snakemake's
# recorded code, parameters or input lists change: shipped checkpoints have no inputs
# (rules/common.smk: training_inputs), and that must not read as "inputs changed".
# Code changes are tracked by git and recorded in every output's attributes instead.
rerun-triggers: mtime
