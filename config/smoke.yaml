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
