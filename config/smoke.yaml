# Smoke profile: the whole pipeline in minutes, for CI. Same code paths, tiny sizes.
profile: smoke
seed: 0
device: cpu
wind_dir: wind_data/smoke
checkpoint_dir: checkpoints/smoke
results_dir: results/smoke

wind:
  n_fields: 6
  n_test: 2
  sim_grid: 64
  store_grid: 32
  steps_per_frame: 10
  spinup: 2.0
  window: 10.0

swarm:
  # 3 x 3 teams and 10 s episodes (150 steps) fit the 10 s smoke winds
  n: 9
  k: 4
  episode_steps: 150

train:
  total_timesteps: 1800
  num_envs: 4
  learning_starts: 600
  batch_size: 16
  update_ratio: 0.25
  log_every: 600
  checkpoint_every: 1200
  eval_every: 600
  eval_envs: 2
  val_fields: 1  # of the 4 train fields: the training curves' validation split

evaluation:
  episodes: 6  # 3 starts in each test field
  batch_envs: 6
  n: 9
  k: 4
  bootstrap_reps: 1000
  table_times: [0, 2, 4, 6, 8, 10]
  k_values: [2, 4]
  n_values: [9, 16]

workflow:
  # the conditions study at smoke size (CI runs its rules); the budget study's validation
  # split needs the default profile's 50 train fields
  studies: [conditions]
  train_seeds: [0, 1]
  extra_seeds: [0]
  sensitivity_seeds: [0]
