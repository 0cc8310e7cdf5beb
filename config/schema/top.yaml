$schema: https://json-schema.org/draft/2020-12/schema
title: windswarm profile
description: >
  A windswarm configuration profile. Each section is described by its own fragment
  config/schema/<section>.yaml; config/README.md explains the profiles.
type: object
additionalProperties: false
properties:
  profile:
    type: string
    description: Name of the profile (smoke, default, paper); recorded in every output.
    default: default
  seed:
    type: integer
    minimum: 0
    description: Root seed; every random source of every stage derives from it.
    default: 0
  device:
    type: string
    enum: [cpu, cuda]
    description: Torch device for simulation and training; cuda is used only when present.
    default: cpu
  wind_dir:
    type: string
    description: Folder of the wind files, index.csv and SHA256SUMS (relative to the project root).
    default: wind_data
  checkpoint_dir:
    type: string
    description: Folder of the trained checkpoints and their sidecars.
    default: checkpoints
  results_dir:
    type: string
    description: Folder of intermediate results (evaluation records, training curves, logs).
    default: results
