type: object
additionalProperties: false
default: {}
description: >
  Studies beyond the paper run as Snakemake parameter spaces (snakemake.utils.Paramspace):
  angle tolerance (random contact-angle errors) and drive amplitude (GMSP at a WSL into the
  nonlinear regime). `full_size` picks the `full` grids instead of the small `default` ones.
properties:
  full_size: {type: boolean, default: false, description: "false: the small default grids (seconds); true: the full grids (minutes to hours; meant for a cluster profile)."}
  chain: {type: ["string", "null"], default: null, description: "The configured chain (a key of `chains`) whose angles the sweeps perturb; null (default) turns the studies stage (sweeps, calibration, claims) off."}
  gmsp_fwhm_s: {type: number, exclusiveMinimum: 0, default: 8.2e-4, description: "FWHM of the Gaussian-modulated sine pulse, s (paper 0.82 ms)."}
  ringdown_s: {type: number, exclusiveMinimum: 0, default: 4.0e-3, description: "Record kept after the pulse for the ring-down spectrum, s (resolution 1/ringdown_s before peak refinement)."}
  solver:
    $ref: solver.schema.yaml
  angle_tolerance:
    type: object
    additionalProperties: false
    default: {}
    description: Random contact-angle errors, uniform in +-half_width, independent per contact, seeded.
    properties:
      nonlinear_amplitude_m: {type: number, exclusiveMinimum: 0, default: 3.8e-9, description: "GMSP amplitude of the nonlinear checks, m (3.8 nm: the chirp drive that transmits the paper's 0.55 N)."}
      default:
        type: object
        additionalProperties: false
        default: {}
        properties: &angle_grid
          half_widths_deg:
            type: array
            minItems: 1
            items: {type: number, minimum: 0, maximum: 4.9}
            default: [1.25]
            description: "Half-widths of the uniform angle errors, deg (1.25: the experiment's 2.5 deg resolution); below the smallest contact angle (5 deg)."
          seeds:
            type: array
            minItems: 1
            items: {type: integer, minimum: 0}
            default: [0, 1]
            description: "One Paramspace job per (half_width, seed); numpy default_rng(seed)."
          samples_per_seed: {type: integer, minimum: 1, default: 250, description: "Random chains per job (linear eigenmodes)."}
          nonlinear_per_seed: {type: integer, minimum: 0, default: 1, description: "Of those, how many also run the nonlinear model (one GMSP per WSL)."}
      full:
        type: object
        additionalProperties: false
        default: {half_widths_deg: [0.3125, 0.625, 1.25, 2.5], seeds: [0, 1, 2, 3, 4, 5, 6, 7], samples_per_seed: 1000, nonlinear_per_seed: 4}
        properties: *angle_grid
  amplitude:
    type: object
    additionalProperties: false
    default: {}
    description: >
      GMSP centred on a WSL's linear frequency; `drive` is the amplitude in units of the linear
      estimate of where a contact first opens (so 1 is the opening point for every WSL).
    properties:
      default:
        type: object
        additionalProperties: false
        default: {}
        properties: &amp_grid
          wsl:
            type: array
            minItems: 1
            items: {type: string, pattern: "^WSL[1-9][0-9]*$"}
            default: [WSL1]
            description: "WSL labels of the chain (WSL1 nearest the actuator)."
          drives:
            type: array
            minItems: 1
            items: {type: number, exclusiveMinimum: 0, maximum: 3}
            default: [0.0043, 0.3, 0.6, 0.9, 1.2]
            description: "Drive amplitudes over the linear opening estimate (dimensionless)."
      full:
        type: object
        additionalProperties: false
        default: {wsl: [WSL1, WSL2, WSL3], drives: [0.0043, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5]}
        properties: *amp_grid
