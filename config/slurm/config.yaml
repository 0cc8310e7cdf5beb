# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm), at the paper's
# scale:   snakemake --profile config/slurm all
# It reads config/paper.yaml; edit the partitions (and account) to your cluster's names.
configfile: config/paper.yaml
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_partition: "cpu"
  # slurm_account: "my-lab"
  runtime: 30          # minutes
  mem_mb: 4000
  cpus_per_task: 1

set-threads:
  train_agent: 4
  train_sensitivity: 4

set-resources:
  generate_wind:       # 256^2 fluidsim run, ~75 s of simulated time
    runtime: 120
    mem_mb: 8000
  index_wind:
    runtime: 60
    mem_mb: 8000
  train_agent:         # 5e6 SAC steps on one GPU
    slurm_partition: "gpu"
    runtime: 2880
    mem_mb: 32000
    cpus_per_task: 4
    gres: "gpu:1"
  train_sensitivity:   # n up to 100 robots: more memory for the replay buffer
    slurm_partition: "gpu"
    runtime: 4320
    mem_mb: 64000
    cpus_per_task: 4
    gres: "gpu:1"
  evaluate_agent:
    runtime: 60
    mem_mb: 8000
  evaluate_sensitivity_n:  # one trained team size at every test size: 8 evaluations
    runtime: 600
    mem_mb: 16000
