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
