type: object
additionalProperties: false
description: What the Snakemake workflow trains and evaluates (read only by rules/*.smk).
properties:
  train_seeds:
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    description: Training seeds of every ablation model of the paper (Table I, Fig. 8).
    default: [0, 1, 2]
  extra_seeds:
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    description: Training seeds of the learned variants beyond the paper.
    default: [0]
  sensitivity_seeds:
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    description: Training seeds of the sensitivity models (k and formation-size sweeps).
    default: [0]
  extra_models:
    type: array
    items: {type: string, enum: [residual_dob, full_prevcomp, mlp_base_prevcomp]}
    description: Learned variants beyond the paper added to the ablation table and figure.
    default: [residual_dob, full_prevcomp, mlp_base_prevcomp]
  studies:
    type: array
    items: {type: string, enum: [conditions, budget]}
    uniqueItems: true
    description: >-
      Studies beyond the paper that `all` builds (config/studies/<study>.yaml, docs/studies.md):
      conditions (ours to the authors' as-run conditions, factor by factor) and budget (error
      against training budget).
    default: []
  study_winds:
    type: array
    items: {type: string}
    uniqueItems: true
    description: >-
      Wind releases beyond the profile's own (the conditions study's `winds`, e.g. authors:
      wind_data/authors, the authors' wind strength) whose conditions the conditions study
      runs; conditions in a release not listed here are left out (the smoke profile lists
      none, so CI neither simulates nor trains in them).
    default: []
