type: object
additionalProperties: false
description: 'Wind dataset: fluidsim ns2d runs stored as CF netCDF (windswarm.wind.config.WindConfig).'
properties:
  seed:
    type: integer
    description: Root seed; field i uses the seed derived from (seed, i) by :meth:`field_seed`. Defaults
      to the top-level seed.
    minimum: 0
  n_fields:
    type: integer
    description: Number of fields (ids 0 .. n_fields - 1).
    default: 60
    minimum: 2
  n_test:
    type: integer
    description: Fields held out for testing, drawn by id from the root seed.
    default: 10
    minimum: 1
  domain_length:
    type: number
    description: Side of the square periodic domain, m.
    default: 10.0
    exclusiveMinimum: 0
  sim_grid:
    type: integer
    description: fluidsim grid points per side.
    default: 128
    minimum: 16
  store_grid:
    type: integer
    description: Stored grid points per side (spectral truncation of the simulated field).
    default: 64
    minimum: 8
  spinup:
    type: number
    description: Simulated time before the stored window, s.
    default: 15.0
    minimum: 0
  window:
    type: number
    description: Episode window, s (stored time runs 0 .. window + margin).
    default: 60.0
    exclusiveMinimum: 0
  margin:
    type: number
    description: Extra stored time after the window for time interpolation, s.
    default: 0.5
    minimum: 0
  frame_period:
    type: number
    description: Time between stored frames, s.
    default: 0.1
    exclusiveMinimum: 0
  steps_per_frame:
    type: integer
    description: Fixed RK4 time steps per frame (dt = frame_period / steps_per_frame).
    default: 16
    minimum: 1
  forcing_type:
    type: string
    description: 'fluidsim forcing type (code-as-run: tcrandom_anisotropic).'
    default: tcrandom_anisotropic
    enum:
    - tcrandom
    - tcrandom_anisotropic
  forcing_nkmin:
    type: integer
    description: Smallest forced wavenumber, in units of 2 pi / domain_length.
    default: 0
  forcing_nkmax:
    type: integer
    description: Largest forced wavenumber, in units of 2 pi / domain_length.
    default: 2
  forcing_rate:
    type: number
    description: Energy injection rate of the forcing, m2 s-3.
    default: 0.25
    minimum: 0
  forcing_time_correlation:
    type: number
    description: Time between independent random forcing patterns, s.
    default: 1.0
    exclusiveMinimum: 0
  init_rms_speed:
    type: number
    description: Root-mean-square speed of the seeded random initial field, m s-1.
    default: 2.0
    exclusiveMinimum: 0
  init_peak_wavenumber:
    type: number
    description: Peak of the initial energy spectrum, in units of 2 pi / domain_length.
    default: 3.0
    exclusiveMinimum: 0
  viscosity:
    type: number
    description: 'Kinematic viscosity nu_2, m2 s-1 (air: mu / rho).'
    default: 1.528716216216216e-05
    minimum: 0
  hyperviscosity_coef:
    type: number
    description: 'nu_8 = coef * max_speed / k_d**7: at the dealiasing wavenumber k_d the hyperviscous
      damping rate equals the advection rate of the bound speed.'
    default: 1.0
    minimum: 0
  max_speed:
    type: number
    description: Bound on the wind speed over the stored window, m s-1.
    default: 15.0
    exclusiveMinimum: 0
  rescale_safety:
    type: number
    description: A field above the bound is re-simulated with u -> c u, c = safety * bound / max.
    default: 0.97
    exclusiveMinimum: 0
    maximum: 1
  compression_level:
    type: integer
    description: zlib level of the netCDF variables (1-9).
    default: 4
    minimum: 1
    maximum: 9
  source:
    type: string
    description: 'Where the wind stage gets the files: generate (fluidsim) or fetch (download
      the canonical files from url and check them against the committed SHA256SUMS).'
    default: generate
    enum:
    - generate
    - fetch
  url:
    type: string
    description: 'Base URL of a wind release for source: fetch (the canonical one is not published
      yet; empty: none).'
    default: ''
