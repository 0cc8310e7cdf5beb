# Schema fragment of the `train` section: windswarm.training.sac.SACConfig, one key per field.
# `seed` and `device` have no default here on purpose: when a profile's train section does
# not set them, windswarm.config.section() passes the top-level `seed` and `device` down.
type: object
additionalProperties: false
properties:
  seed:
    type: integer
    minimum: 0
    description: >-
      Root seed of the run (network initialisation, exploration noise, replay sampling,
      environments); default: the profile's top-level seed. `windswarm train --seed` overrides it.
  device:
    type: string
    enum: [cpu, cuda]
    description: Torch device of the networks and the simulator; default the top-level device.
  num_threads:
    type: integer
    minimum: 0
    description: "Torch intra-op threads of the run, count (0: torch's default)."
    default: 1
  total_timesteps:
    type: integer
    minimum: 1
    description: >-
      Team-graph transitions to collect, summed over environments, count (paper: 5e6 steps).
    default: 5000000
  num_envs:
    type: integer
    minimum: 1
    description: >-
      Environments stepped in lockstep, count; one step adds num_envs team graphs to the replay.
    default: 8
  buffer_size:
    type: integer
    minimum: 1
    description: "Replay capacity, team graphs (paper: 2e5)."
    default: 200000
  gamma:
    type: number
    minimum: 0
    maximum: 1
    description: "Discount factor per control step, dimensionless (code-as-run: 0.95)."
    default: 0.95
  tau:
    type: number
    minimum: 0
    maximum: 1
    description: "Polyak rate of the target critics per update, dimensionless (code-as-run)."
    default: 0.005
  batch_size:
    type: [integer, "null"]
    minimum: 1
    description: >-
      Team graphs per update, count; null: 1024 // floor(sqrt(n)) (code-as-run; 204 at n = 25).
    default: null
  learning_starts:
    type: integer
    minimum: 0
    description: >-
      Transitions with uniform random actions before learning starts, count (code-as-run: 5000).
    default: 5000
  policy_lr:
    type: number
    exclusiveMinimum: 0
    description: "Adam learning rate of the actor, per update (paper: 1e-3)."
    default: 0.001
  q_lr:
    type: number
    exclusiveMinimum: 0
    description: "Adam learning rate of the critics and the temperature, per update (paper: 1e-3)."
    default: 0.001
  update_ratio:
    type: number
    exclusiveMinimum: 0
    description: "Gradient updates per collected transition, ratio (code-as-run: 1)."
    default: 1.0
  policy_frequency:
    type: integer
    minimum: 1
    description: Critic updates per actor and temperature update, count.
    default: 1
  target_network_frequency:
    type: integer
    minimum: 1
    description: Critic updates per soft update of the target critics, count.
    default: 1
  alpha:
    type: number
    exclusiveMinimum: 0
    description: "Initial entropy temperature, nats^-1 reward units (code-as-run: 0.1)."
    default: 0.1
  autotune:
    type: boolean
    description: "Learn the temperature toward target_entropy (paper: learned)."
    default: true
  target_entropy:
    type: [number, "null"]
    description: >-
      Target entropy of pi(. | s) per robot, nats, of the action in the unit box;
      null: -dim(A) = -2 (code-as-run: -13).
    default: null
  aggregation:
    type: string
    enum: [sum, mean]
    description: >-
      Neighbour term of the graph layers: mean (code-as-run) or sum (the paper's equation).
      With |N_i| = k for every robot the two are the same function class (Theta2 scaled by
      1/k); the choice was measured on the validation fields (docs/statistics.md).
    default: mean
  graph_layers:
    type: integer
    minimum: 1
    description: Graph layers of the GCNN encoders, each 64 wide (paper 2; code-as-run 3).
    default: 2
  snapshots:
    type: array
    items:
      type: integer
      minimum: 1
    description: >-
      Transitions at which a complete copy <checkpoint>.step<N>.pt is kept (budget studies;
      taken at the episode end that reaches N, so N should be a multiple of num_envs x
      episode_steps). Nothing in a run depends on total_timesteps, so a snapshot is the
      shorter run's checkpoint.
    default: []
  normalize_obs:
    type: boolean
    description: >-
      Scale the node inputs by their mean and std over the random seed steps, then frozen
      (the statistics are saved with the weights).
    default: true
  log_every:
    type: integer
    minimum: 1
    description: Transitions between progress lines and training-curve rows, count.
    default: 20000
  checkpoint_every:
    type: integer
    minimum: 1
    description: >-
      Transitions between resumable saves, count (taken at the next episode end); a killed
      run loses at most this much plus one episode.
    default: 200000
  eval_every:
    type: integer
    minimum: 0
    description: >-
      Transitions between held-out evaluations, count (taken at the next episode end); 0: none.
    default: 200000
  eval_envs:
    type: integer
    minimum: 1
    description: Held-out episodes per evaluation (deterministic policy tanh(mu), fixed seed), count.
    default: 4
  eval_split:
    type: string
    enum: [train, val, test]
    description: >-
      Wind split of the held-out evaluation during training: val (the validation fields,
      train.val_fields), train or test. For the training curves and design choices only,
      never used to select a checkpoint; the test fields serve the frozen evaluation only.
    default: val
  val_fields:
    type: integer
    minimum: 0
    description: >-
      Recorded train fields held out as the validation split, count: drawn from the
      profile's root seed (windswarm.swarm.winds.validation_ids), never trained on; index.csv
      keeps its train/test split. 0: no validation split, SAC trains on every train field.
    default: 5
