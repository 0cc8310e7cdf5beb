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
# skip: [model, ...] leaves a model out of one condition; the table then shows it as not
# run, never as the default model (every model runs in this release)
controllers: [tracking, observer]
# the winds each condition runs in: release 2 (the profile's own, wind_data/) unless a
# condition names another release here. `set` holds the profile keys of that release's
# files (windswarm.wind.release.AUTHORS_WIND; tests/studies check that they agree), and
# `baselines` the section-1 rows (runs/default/results/baselines/choices.csv, constants
# chosen on release 2's validation fields) scored beside tracking only and the observer
winds:
  authors:
    label: the authors' wind strength (release authors-1, wind_data/authors)
    set:
      wind_dir: wind_data/authors
      wind.forcing_rate: 0.9
      wind.init_rms_speed: 2.7
      wind.max_speed: 35.0
      wind.steps_per_frame: 28
    baselines: [residual, decoded_tracking_reward, decoded_tracking_position, extrapolating]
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
  reward:
    label: reward −1000 ‖e‖₂
    set: {swarm.reward_norm: l2, swarm.reward_scale: 1000.0}
  sum:
    label: sum aggregation (paper text)
    set: {train.aggregation: sum}
    models: [full]  # the MLPs have no neighbour term
  layers:
    label: 3 graph layers
    set: {train.graph_layers: 3}
    models: [full]  # the MLPs have no graph layers
  entropy:
    label: target entropy -13
    set: {train.target_entropy: -13.0}
  batch:
    label: batch 204 (1024 // sqrt(n))
    set: {train.batch_size: null}
  x_sim:
    label: x_sim from the true state
    set: {swarm.prediction_state: true_state}
  interior:
    label: 9 interior robots scored
    set: {}
    robots: interior  # the ours evaluations, scored on the interior robots only
  noise_pressure:
    label: sensor noise and dynamic pressure
    set: {swarm.noise_position: 0.1, swarm.noise_velocity: 0.1, swarm.noise_pressure: 1.0,
          swarm.pressure_model: dynamic}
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
  # the same factors in the authors' wind strength (winds.authors): 2 seeds where the
  # comparison is the headline (ours, all as-run), 1 elsewhere
  authors_ours:
    label: ours (default)
    winds: authors
    seeds: [0, 1]
    set: {}
  authors_noise:
    label: sensor noise 0.1 m, 0.1 m/s, 1 Pa
    winds: authors
    set: {swarm.noise_position: 0.1, swarm.noise_velocity: 0.1, swarm.noise_pressure: 1.0}
  authors_pressure:
    label: dynamic pressure sensed
    winds: authors
    set: {swarm.pressure_model: dynamic}
  authors_noise_pressure:
    label: sensor noise and dynamic pressure
    winds: authors
    set: {swarm.noise_position: 0.1, swarm.noise_velocity: 0.1, swarm.noise_pressure: 1.0,
          swarm.pressure_model: dynamic}
  authors_as_run:
    label: all as-run factors together
    winds: authors
    seeds: [0, 1]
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
