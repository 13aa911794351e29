$schema: "https://json-schema.org/draft/2020-12/schema"
title: granular-wsl configuration
description: >
  All quantities in SI units. Numbers in scientific notation need a dot and a signed
  exponent (7.2e+10), otherwise YAML reads them as strings.
type: object
additionalProperties: false
required: [material, precompression_N, boundary, chains, scenes]
properties:
  material:
    description: Cylinder material and geometry (paper Sec. II, fused quartz).
    type: object
    additionalProperties: false
    required: [density, youngs_modulus, poisson_ratio, radius, height]
    properties:
      density: {type: number, exclusiveMinimum: 0, description: "rho in kg/m^3 (paper 2187)."}
      youngs_modulus: {type: number, exclusiveMinimum: 0, description: "E in Pa (paper 7.2e+10)."}
      poisson_ratio: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, description: "nu, in (-1, 0.5) (paper 0.17)."}
      radius: {type: number, exclusiveMinimum: 0, description: "R in m (paper 9.0e-3)."}
      height: {type: number, exclusiveMinimum: 0, description: "H in m (paper 1.8e-2)."}
  precompression_N:
    type: number
    exclusiveMinimum: 0
    description: Static compression F0 in N (paper 100).
  boundary:
    $ref: boundary.schema.yaml
  damping_tau_s:
    type: number
    exclusiveMinimum: 0
    default: 1.25e-2
    description: >
      Damping time tau in s of the viscous force -(m/tau) u' (Eq. 4). Default 12.5 ms; the paper
      prints 0.0125 ms, which gives Q ~ 1.6 (docs/paper_notes.md 5).
  contact_law:
    type: object
    additionalProperties: false
    default: {}
    properties:
      eccentricity:
        enum: [approx, exact]
        default: approx
        description: "approx: the paper's r2/r1 = ((1+cos a)/(1-cos a))^(-2/3); exact: Johnson's transcendental equation."
      table_n_angles:
        type: integer
        minimum: 2
        default: 180
        description: Number of angles, evenly spaced in (0, 90] deg, in results/tables/contact_law.csv.
  solver:
    $ref: solver.schema.yaml
  psd:
    type: object
    additionalProperties: false
    default: {}
    properties:
      window: {type: string, default: hann, description: "scipy.signal window name."}
      nperseg:
        type: [integer, "null"]
        minimum: 16
        default: null
        description: Welch segment length in samples; null = one periodogram over the whole record.
      t_start_s: {type: number, minimum: 0, default: 0.0, description: "Start of the analysed record, s."}
      f_max_hz: {type: number, exclusiveMinimum: 0, default: 50000.0, description: "Highest stored frequency, Hz."}
  wsl:
    type: object
    additionalProperties: false
    default: {}
    description: WSL peak-picking criteria (granular_wsl.analysis.wsl), the same for PSD and eigenmodes.
    properties:
      max_participation: {type: number, minimum: 1, default: 4.0, description: "Largest participation number of a localised mode."}
      amplitude_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "peak_particles: amplitude >= this fraction of the largest."}
      prominence_decades: {type: number, exclusiveMinimum: 0, default: 0.5, description: "PSD peak prominence in decades of the chain-summed PSD."}
  chains:
    type: object
    minProperties: 1
    description: >
      Named chains; N = len(angles_deg) + 1 particles. A chain may set its own material,
      precompression_N and boundary (merged over the global ones, pipeline.resolve.chain_settings);
      its tables and its scenes use them.
    additionalProperties:
      type: object
      additionalProperties: false
      required: [angles_deg]
      properties:
        angles_deg:
          type: array
          minItems: 2
          items: {type: number, minimum: 1.0e-3, maximum: 90}
          description: "Contact angles in degrees, in [0.001, 90], contact 1 at the actuator (below 0.001 deg Eq. (2) cannot be evaluated in double precision)."
        n_particles:
          type: integer
          minimum: 3
          description: Optional check; must equal len(angles_deg) + 1.
        description: {type: string}
        material:
          $ref: material_override.schema.yaml
        precompression_N:
          type: number
          exclusiveMinimum: 0
          description: The chain's own static compression F0 in N (default the global precompression_N); its scenes inherit it.
        boundary:
          type: object
          additionalProperties: false
          minProperties: 1
          description: The chain's own end springs (any of the keys of the global boundary, merged over it); its scenes inherit them.
          properties:
            k_actuator_N_per_m: {type: number, exclusiveMinimum: 0, description: "k_a of this chain, N/m."}
            k_wall_N_per_m: {type: number, exclusiveMinimum: 0, description: "k_e of this chain, N/m."}
  scenes:
    type: object
    minProperties: 1
    additionalProperties:
      $ref: scene.schema.yaml
  designs:
    $ref: designs.schema.yaml
  numerics:
    $ref: numerics.schema.yaml
  experiment:
    $ref: experiment.schema.yaml
  figures:
    $ref: figures.schema.yaml
  sweeps:
    $ref: sweeps.schema.yaml
  calibration:
    $ref: calibration.schema.yaml
  claims:
    $ref: claims.schema.yaml
  sensitivity:
    $ref: sensitivity.schema.yaml
