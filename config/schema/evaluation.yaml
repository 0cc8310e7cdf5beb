# Schema fragment of the `evaluation` section: windswarm.evaluation.protocol.EvalConfig,
# one key per field. `seed` and `device` have no default here on purpose: when a profile's
# evaluation section does not set them, windswarm.config.section() passes the top-level
# `seed` and `device` down.
type: object
additionalProperties: false
description: >
  The frozen evaluation protocol and its statistics (windswarm.evaluation.protocol.EvalConfig).
properties:
  seed:
    type: integer
    minimum: 0
    description: >-
      Root seed of the evaluation episodes (field placements, sensor noise) and of the
      bootstrap generator, count; default: the profile's top-level seed.
  device:
    type: string
    enum: [cpu, cuda]
    description: Torch device of the simulation and the policies; default the top-level device.
  num_threads:
    type: integer
    minimum: 0
    description: "Torch intra-op threads during an evaluation, count (0: torch's default)."
    default: 1
  split:
    type: string
    enum: [train, val, test]
    description: >-
      Wind split the episodes run in: test (the frozen evaluation), val (the validation
      fields of train.val_fields: design choices) or train.
    default: test
  episodes:
    type: integer
    minimum: 2
    description: >-
      Evaluation episodes per method, count; a multiple of the split's F fields: episode i
      runs in field i mod F, each from its own start (paper: 20 episodes, layout unstated).
    default: 30
  batch_envs:
    type: integer
    minimum: 1
    description: >-
      Episodes simulated together, count; part of the protocol, since it fixes the
      floating-point arithmetic of the batched policies.
    default: 20
  n:
    type: integer
    minimum: 1
    description: "Robots per team unless an experiment varies it, count; a perfect square (paper: 25)."
    default: 25
  k:
    type: integer
    minimum: 1
    description: "Neighbours per robot unless an experiment varies it, count (paper: 12)."
    default: 12
  episode_steps:
    type: [integer, "null"]
    minimum: 1
    description: "Control steps per episode, count; null: the swarm section's (900 x 1/15 s = 60 s)."
    default: null
  confidence:
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 1
    description: Coverage of the confidence intervals, probability (paper 0.95).
    default: 0.95
  bootstrap_reps:
    type: integer
    minimum: 1
    description: Bootstrap replicates per interval, count (rliable's default is 50000).
    default: 10000
  estimator:
    type: string
    enum: [mean, iqm, auto]
    description: >-
      Point estimate of every table and figure: mean (the paper's statistic), iqm
      (interquartile mean of the pooled seed x unit scores) or auto (iqm when every learned
      method has iqm_min_seeds seeds, else mean).
    default: mean
  iqm_min_seeds:
    type: integer
    minimum: 1
    description: With estimator auto, the training seeds every learned method needs for the IQM, count.
    default: 3
  ci_unit:
    type: string
    enum: [field, episode]
    description: >-
      Independent unit of the confidence intervals: field (the episodes of one wind field
      are averaged first, then fields, and training seeds, are resampled; episodes of one
      field correlate at about 0.9) or episode (treats every episode as independent: too
      narrow, kept for comparison).
    default: field
  table_times:
    type: array
    items:
      type: number
      minimum: 0
    minItems: 1
    description: Columns of the ablation table, s; a time one step past the end reads the last step.
    default: [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
  classical:
    type: array
    items:
      type: string
      # the built-in names (windswarm.swarm.controllers.CONTROLLERS)
      enum: [tracking, observer, integral, oracle, residual, decoded_tracking, extrapolating,
             lowpass_observer, fused_observer]
    description: >-
      Built-in classical controllers the workflow evaluates beside the learned models (a
      controller of your own is evaluated with windswarm evaluate --method module:Class).
    default: [tracking, observer, oracle]
  k_values:
    type: array
    items:
      type: integer
      minimum: 1
    minItems: 1
    description: Neighbourhood sizes of the sensitivity experiment at n = evaluation.n, count.
    default: [2, 4, 8, 12, 16]
  n_values:
    type: array
    items:
      type: integer
      minimum: 1
    minItems: 1
    description: >-
      Formation sizes of the sensitivity experiment (trained x tested) at k = evaluation.k,
      count; perfect squares.
    default: [9, 16, 25, 36, 49, 64, 81, 100]
