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
    description: >
      Monte Carlo of random contact-angle errors, uniform in +-half_width, independent per contact
      (granular_wsl.studies.monte_carlo). Per half-width, n_samples chains numbered 0..n_samples-1
      are cut into ceil(n_samples / batch_size) jobs; chain i draws its errors from
      numpy SeedSequence([seed, i]) alone, so the merged tables do not depend on batch_size.
    properties:
      nonlinear_amplitude_m: {type: number, exclusiveMinimum: 0, default: 3.8e-9, description: "GMSP amplitude of the nonlinear checks, m (3.8 nm: the chirp drive that transmits the paper's 0.55 N)."}
      solver:
        $ref: solver.schema.yaml
        description: "Integrator of the nonlinear chains, all of a job's runs in one integrate.simulate_batch call (lanes = 1: each run keeps its own step): method dop853-numba or auto."
      lanes: {type: integer, minimum: 1, default: 1, description: "simulate_batch lock-step group size of the nonlinear runs. 1: every run keeps its own adaptive step, so the tables do not depend on batch_size (bit for bit); 16: 0.8-3.3x less CPU, load dependent (benchmarks/mc_throughput.py, docs/cluster.md), but a run's result then depends on its group, i.e. on batch_size, at the solver tolerance."}
      default:
        type: object
        additionalProperties: false
        default: {}
        description: "The small study of the default run (2 jobs, seconds)."
        properties: &angle_grid
          half_widths_deg:
            type: array
            minItems: 1
            items: {type: number, minimum: 0, maximum: 4.9}
            default: [1.25]
            description: "Half-widths of the uniform angle errors, deg (1.25: the experiment's 2.5 deg resolution); below the smallest contact angle (5 deg). The same standard errors serve every half-width (common random numbers)."
          seed:
            type: integer
            minimum: 0
            default: 0
            description: "Base seed of the study: chain i draws from numpy.random.default_rng(SeedSequence([seed, i]))."
          n_samples: {type: integer, default: 500, description: "Random chains per half-width (>= 2). A +-1 % (95 %) interval on the WSL frequencies' standard deviation needs ~7,700 (uniform-like, excess kurtosis -1.2) to ~19,200 (normal) chains: column n_for_1pct_sigma of angle_tolerance_summary.csv."}
          batch_size: {type: integer, default: 250, description: "Chains per job (>= 1): one sweep_angle_tolerance job per (half-width, batch of batch_size consecutive chains); the last batch may be shorter."}
          nonlinear_every: {type: integer, default: 250, description: "Chains with index i % nonlinear_every == 0 also run the nonlinear model (one GMSP per WSL); 1: all, 0: none (>= 0)."}
      full:
        type: object
        additionalProperties: false
        default: {half_widths_deg: [0.3125, 0.625, 1.25, 2.5], seed: 0, n_samples: 20000, batch_size: 2000, nonlinear_every: 100}
        description: "The full study (sweeps.full_size: true): 40 jobs of 2,000 chains, 200 nonlinear chains per half-width."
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
