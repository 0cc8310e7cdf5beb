# Paper profile: the paper's scale (256^2 winds, 5e6 training steps). Meant for a cluster
# (config/slurm) or a GPU; `device: cuda` is honoured when a GPU is present.
profile: paper
seed: 0
device: cuda  # falls back to the CPU (with a log line) where no GPU is present
wind_dir: wind_data/paper
checkpoint_dir: checkpoints/paper
results_dir: results/paper

wind:
  n_fields: 60
  n_test: 10
  sim_grid: 256
  store_grid: 128
  # a finer grid resolves larger wavenumbers: keep the RK4 step inside its stability region
  steps_per_frame: 32
  spinup: 15.0
  window: 60.0

swarm:
  n: 25
  k: 12
  episode_steps: 900

train:
  # the paper: 5e6 steps, replay 2e5, one update per step (code-as-run batch 1024 // sqrt(n))
  total_timesteps: 5000000
  num_envs: 1
  batch_size: null
  update_ratio: 1.0
  learning_starts: 5000
  num_threads: 2

evaluation:
  episodes: 20
  batch_envs: 20
  bootstrap_reps: 50000

workflow:
  train_seeds: [0, 1, 2, 3, 4]
  extra_seeds: [0, 1, 2]
  sensitivity_seeds: [0, 1, 2]
