# Default profile: what `snakemake --cores 2 all` runs on a 2-core laptop.
profile: default
seed: 0
device: cpu
wind_dir: wind_data
checkpoint_dir: checkpoints
results_dir: results

wind:
  # 60 fields, 50 train / 10 test by id; simulated at 128^2, stored at 64^2 (0.156 m spacing,
  # 5 nodes per 0.8 m lattice spacing) so that the dataset stays under 3 GB.
  n_fields: 60
  n_test: 10
  sim_grid: 128
  store_grid: 64
  spinup: 15.0
  window: 60.0

swarm:
  # the paper's Experiment 1-3 team: 25 robots, 12 neighbours, 60 s episodes
  n: 25
  k: 12
  episode_steps: 900

train:
  # 6 episodes of 8 teams (43 200 team-steps) and 9 002 SAC updates per model (2 per
  # collection step from the one that completes the 7 200 random transitions on: 4 501
  # steps): about 4 min per model on one core, so every model fits in the 2-hour budget.
  total_timesteps: 43200
  num_envs: 8
  learning_starts: 7200
  batch_size: 32
  update_ratio: 0.25
  log_every: 3600
  checkpoint_every: 14400
  eval_every: 7200
  eval_envs: 4
  num_threads: 1
  # the schema's validation split: 5 of the 50 train fields are never trained on; they
  # serve the curves and every design choice (docs/statistics.md)

evaluation:
  episodes: 30  # 3 starts in each test field
  batch_envs: 30
  n: 25
  k: 12
  bootstrap_reps: 10000

workflow:
  # the studies of docs/studies.md (config/studies/*.yaml) that the `studies` target
  # builds; `all` is the paper's pipeline alone (2 h on 2 cores)
  studies: [conditions, budget]
  # the releases beyond wind_data/ the conditions study also runs in: authors (the
  # authors' wind strength, wind_data/authors, its data card: 60 fields, about 30 min on
  # 2 cores to simulate; `snakemake --cores 2 study_winds` builds just them)
  study_winds: [authors]
  train_seeds: [0, 1, 2]
  extra_seeds: [0]
  sensitivity_seeds: [0]
