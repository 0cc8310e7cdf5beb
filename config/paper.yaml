# Paper profile: the paper's scale (256^2 winds, 5e6 training steps). Meant for a cluster
# (config/slurm) or a GPU; `device: cuda` is honoured when a GPU is present.
profile: paper
seed: 0
device: cpu
wind_dir: wind_data/paper
checkpoint_dir: checkpoints/paper
results_dir: results/paper

wind:
  n_fields: 60
  n_test: 10
  sim_grid: 256
  store_grid: 128
  # a finer grid resolves larger wavenumbers: keep the RK4 step inside its stability region
  steps_per_frame: 40
  spinup: 15.0
  window: 60.0
