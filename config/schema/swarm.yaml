type: object
additionalProperties: false
description: >
  Swarm simulator, sensors, state, reward and classical controllers
  (windswarm.swarm.config.SwarmConfig). Defaults follow the paper's text; the
  code-as-run values are noted per key.
properties:
  n:
    type: integer
    description: Robots per team; a perfect square s^2 (an s x s lattice).
    default: 25
    minimum: 1
  k:
    type: integer
    description: Neighbours per robot in the kNN graph; k >= n - 1 means all other robots.
    default: 12
    minimum: 1
  spacing:
    type: number
    description: Lattice spacing, m.
    default: 0.8
    exclusiveMinimum: 0
  target:
    type: string
    enum: [station, line, circle]
    description: Desired trajectory; station holds the start lattice (what the authors ran).
    default: station
  target_speed:
    type: number
    description: Speed of the moving formation (line, circle), m/s.
    default: 0.5
    minimum: 0
  target_radius:
    type: number
    description: Radius of the path of the circle target, m.
    default: 2.0
    minimum: 0
  mass:
    type: number
    description: Robot mass m, kg.
    default: 0.3
    exclusiveMinimum: 0
  radius:
    type: number
    description: Robot radius, m; the drag area is A = pi radius^2.
    default: 0.1
    exclusiveMinimum: 0
  drag_coefficient:
    type: number
    description: Drag coefficient C_d of the sphere, dimensionless.
    default: 0.47
    minimum: 0
  air_density:
    type: number
    description: Air density rho, kg m-3.
    default: 1.184
    exclusiveMinimum: 0
  dt:
    type: number
    description: Control step (the paper's Delta tau), s; the authors ran 0.066 s.
    default: 0.06666666666666667
    exclusiveMinimum: 0
  substeps:
    type: integer
    description: Explicit-Euler substeps per control step; the action is held over the step.
    default: 10
    minimum: 1
  episode_steps:
    type: integer
    description: Control steps per episode (900 x 1/15 s = 60 s).
    default: 900
    minimum: 1
  drag_update:
    type: string
    enum: [step, substep]
    description: >
      step - drag from the wind at the step's start, held with the action (code-as-run);
      substep - wind re-sampled and drag re-evaluated at every substep.
    default: step
  kp:
    type: number
    description: Proportional gain of the tracking law, s-2 (acceleration units; force = m * ...).
    default: 2.0
    minimum: 0
  kd:
    type: number
    description: Derivative gain of the tracking law, s-1 (acceleration units).
    default: 2.0
    minimum: 0
  noise_position:
    type: number
    description: Standard deviation of the position noise, m (paper 0.001, code-as-run 0.1).
    default: 0.001
    minimum: 0
  noise_velocity:
    type: number
    description: Standard deviation of the velocity noise, m/s (paper 0.001, code-as-run 0.1).
    default: 0.001
    minimum: 0
  noise_pressure:
    type: number
    description: Standard deviation of the pressure noise, Pa (paper 0.1, code-as-run 1.0).
    default: 0.1
    minimum: 0
  pressure_model:
    type: string
    enum: [static, dynamic]
    description: >
      static - the flow's pressure from the dataset, Pa (paper); dynamic - the dynamic
      pressure 0.5 rho |w - v|^2 of the relative wind, Pa (code-as-run).
    default: static
  prediction:
    type: string
    enum: [paper, substep]
    description: >
      Disturbance-free prediction x_sim - paper (one Euler step, eq. sim) or substep
      (the simulator's own substeps, so calm air gives e = 0 exactly).
    default: paper
  prediction_state:
    type: string
    enum: [measured, true_state]
    description: >
      State x_sim starts from - the previous measured state (the paper, what a robot has) or
      the previous true state, true_state (code-as-run).
    default: measured
  state_prev_compensation:
    type: boolean
    description: Append the previous compensation force (N) to s_i, 9 features instead of 7.
    default: false
  reward_norm:
    type: string
    enum: [l1, l2]
    description: Norm of the weighted displacement in the reward, l1 (paper) or l2 (code-as-run).
    default: l1
  reward_scale:
    type: number
    exclusiveMinimum: 0
    description: Factor of the reward, dimensionless (code-as-run 1000, with reward_norm l2).
    default: 1.0
  reward_weights:
    type: array
    items:
      type: number
      minimum: 0
    minItems: 4
    maxItems: 4
    description: beta, weights of e = (e_x, e_y, e_vx, e_vy); per m and per m/s (dimensionless, s).
    default: [1.0, 1.0, 10.0, 10.0]
  force_bound_wind:
    type: number
    description: Wind speed whose drag sets the per-axis compensation bound, m/s (1.967 N at 15).
    default: 15.0
    exclusiveMinimum: 0
  controller:
    type: string
    # the built-in names (windswarm.swarm.controllers.CONTROLLERS), or package.module:Class
    pattern: "^(tracking|observer|integral|oracle|residual|decoded_tracking|extrapolating|lowpass_observer|fused_observer|[^:\\s]+:[A-Za-z_][A-Za-z0-9_]*)$"
    description: >-
      Compensation controller of `windswarm rollout`: tracking (none), observer, integral,
      oracle, or the import path package.module:Class of a CompensationController subclass.
    default: tracking
  observer_cutoff_hz:
    type: [number, "null"]
    exclusiveMinimum: 0
    description: Cut-off of the observer's first-order low-pass filter, Hz; null - no filter.
    default: null
  integral_gain:
    type: number
    description: Integral gain K_i of the integral controller, s-3 (acceleration units).
    default: 1.0
    minimum: 0
