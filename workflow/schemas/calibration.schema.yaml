type: object
additionalProperties: false
default: {}
description: >
  Fit of physical parameters to WSL frequencies (granular_wsl.studies.calibration): synthetic recovery
  cases, then the paper's experimental WSLs (data_ref/wsl_frequencies.csv) under hypotheses.
  Parameters: youngs_modulus (Pa), exponent, stiffening, k_actuator, k_wall (N/m).
properties:
  angle_half_width_deg: {type: number, minimum: 0, default: 1.25, description: "Which angle-tolerance rows give the angle part of each WSL's sigma (must be in the sweep grid)."}
  sigma_floor_hz: {type: number, exclusiveMinimum: 0, default: 25.0, description: "Frequency-reading uncertainty of a measured WSL, Hz (not stated in the paper; 25 Hz = the chirp scene's resolution)."}
  synthetic:
    type: object
    additionalProperties: false
    default: {}
    properties:
      noise_hz: {type: number, minimum: 0, default: 20.0, description: "Gaussian noise added to synthetic frequencies, Hz."}
      seed: {type: integer, minimum: 0, default: 1}
      cases:
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [name, truth, free]
          properties:
            name: {type: string}
            observable: {enum: [wsl, all], default: wsl, description: "wsl: the tracked WSLs; all: every eigenfrequency."}
            truth: &params
              type: object
              additionalProperties: false
              minProperties: 1
              description: Parameter values (SI; exponent and stiffening dimensionless).
              properties:
                youngs_modulus: {type: number, exclusiveMinimum: 0}
                exponent: {type: number, minimum: 0.5, maximum: 5}
                stiffening: {type: number, exclusiveMinimum: 0}
                k_actuator: {type: number, exclusiveMinimum: 0}
                k_wall: {type: number, exclusiveMinimum: 0}
            free: &free
              type: array
              minItems: 1
              items: {enum: [youngs_modulus, exponent, stiffening, k_actuator, k_wall]}
              description: "Fitted parameters; youngs_modulus and stiffening are degenerate (not both)."
  experiment:
    type: object
    additionalProperties: false
    default: {}
    properties:
      hypotheses:
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [name, free]
          properties:
            name: {type: string}
            free: *free
