# Conditions study (docs/studies.md): from our default conditions to the authors' as-run
# ones, one factor at a time, then all of them together. Each condition is the base profile
# with the listed dotted keys changed; the values are docs/fidelity.md's. The base is the
# profile the workflow runs under (config/default.yaml for `snakemake --cores 2 studies`).
seeds: [0]
models: [full, mlp_base]
# the protocol every condition shares, 'ours' included: this release of the study trained
# on all 50 train fields (it predates the validation split of the default profile) and is
# scored on the 10 test fields; it makes no design choice, so the test fields are its place
set: {train.val_fields: 0, train.eval_split: test}
# skip: models a condition does not train in this release (the 2-core budget); the table
# shows them as not run, never as the default model
controllers: [tracking, observer]
conditions:
  ours:  # the baseline: every condition without keys of its own scores its records
    label: ours (default)
    set: {}
  noise:
    label: sensor noise 0.1 m, 0.1 m/s, 1 Pa
    set: {swarm.noise_position: 0.1, swarm.noise_velocity: 0.1, swarm.noise_pressure: 1.0}
  pressure:
    label: dynamic pressure sensed
    set: {swarm.pressure_model: dynamic}
    skip: [mlp_base]
  reward:
    label: reward −1000 ‖e‖₂
    set: {swarm.reward_norm: l2, swarm.reward_scale: 1000.0}
    skip: [mlp_base]
  sum:
    label: sum aggregation (paper text)
    set: {train.aggregation: sum}
    models: [full]  # the MLPs have no neighbour term
  # 3 graph layers alone (train.graph_layers: 3) is not run in this release (the 2-core
  # budget); all as-run includes it
  entropy:
    label: target entropy -13
    set: {train.target_entropy: -13.0}
    skip: [mlp_base]
  batch:
    label: batch 204 (1024 // sqrt(n))
    set: {train.batch_size: null}
    skip: [full]  # 3x the cost of a default model; all as-run includes it
  x_sim:
    label: x_sim from the true state
    set: {swarm.prediction_state: true_state}
    skip: [mlp_base]
  interior:
    label: 9 interior robots scored
    set: {}
    robots: interior  # the ours evaluations, scored on the interior robots only
  as_run:
    label: all as-run factors together
    set:
      swarm.noise_position: 0.1
      swarm.noise_velocity: 0.1
      swarm.noise_pressure: 1.0
      swarm.pressure_model: dynamic
      swarm.reward_norm: l2
      swarm.reward_scale: 1000.0
      train.graph_layers: 3
      train.target_entropy: -13.0
      train.batch_size: null
      swarm.prediction_state: true_state
    robots: interior
