type: object
additionalProperties: false
required: [chain, excitation, duration_s, products]
description: A simulation scene; it computes only its products and what they need.
properties:
  description: {type: string}
  chain: {type: string, description: "Name of a chain under chains: or designs:."}
  duration_s: {type: number, exclusiveMinimum: 0, description: "Simulated time, s."}
  products:
    type: array
    uniqueItems: true
    items:
      enum: [eigen, psd, wsl_peaks, spacetime, experiment, model_error, bloch, fig5]
    description: >
      What the scene produces. eigen: eigenmodes and eigen WSLs of its chain; psd: PSD map;
      wsl_peaks: rows in results/tables/wsl_peaks.csv (chirp only); spacetime: |v| space-time
      data; experiment: synthetic LDV; model_error: error of a simplified model against Eq. (4).
      bloch: a row in results/tables/bloch_oscillations.csv (gmsp); fig5: a panel of Fig. 5
      (a chirp scene gives a PSD map, a gmsp scene a space-time map).
  excitation:
    type: object
    required: [kind]
    description: "The actuator's drive. Its keys depend on kind: a key of another kind is refused, and only this kind's defaults are filled in."
    properties:
      kind: {enum: [chirp, gmsp, impact], description: "chirp: linear chirp; gmsp: Gaussian-modulated sine pulse; impact: particle 1 starts with a velocity, the actuator at rest."}
    allOf:
      - if: {properties: {kind: {const: chirp}}, required: [kind]}
        then:
          additionalProperties: false
          required: [amplitude]
          description: "A linear chirp (granular_wsl.physics.Chirp)."
          properties:
            kind: {const: chirp}
            amplitude: &amplitude
              type: object
              additionalProperties: false
              minProperties: 1
              maxProperties: 1
              description: "Exactly one of displacement_m (actuator amplitude) or max_force_N (target peak dynamic force on the wall sensor, linear estimate over the scene's record; refused when the wave cannot reach the wall within duration_s)."
              properties:
                displacement_m: {type: number, exclusiveMinimum: 0}
                max_force_N: {type: number, exclusiveMinimum: 0}
            strongly_nonlinear: &strongly_nonlinear {type: boolean, default: false, description: "true: the scene is meant to drive past the weakly nonlinear regime (a drive amplitude above 0.1 of the chain's smallest static overlap, granular_wsl.physics.motion.WEAK_DRIVE_OVERLAP_FRACTION, where contacts start to open); false: such a drive is refused before any job runs. The pipeline's own studies that drive past contact opening (sweeps.amplitude, the stability suite's large_drive case) set their drives themselves and are not scenes."}
            f_start_hz: {type: number, exclusiveMinimum: 0, default: 5000.0, description: "Chirp start frequency, Hz."}
            f_end_hz: {type: number, exclusiveMinimum: 0, default: 30000.0, description: "Chirp end frequency, Hz."}
            sweep_s: {type: number, exclusiveMinimum: 0, default: 0.02, description: "Chirp sweep time, s (at most duration_s)."}
            taper_s: {type: number, minimum: 0, default: 2.0e-4, description: "Raised-cosine ramp at both chirp ends, s (at most sweep_s / 2)."}
      - if: {properties: {kind: {const: gmsp}}, required: [kind]}
        then:
          additionalProperties: false
          required: [amplitude]
          description: "A Gaussian-modulated sine pulse (granular_wsl.physics.GaussianPulse)."
          properties:
            kind: {const: gmsp}
            amplitude: *amplitude
            strongly_nonlinear: *strongly_nonlinear
            f_center_hz:
              type: [number, string]
              description: "GMSP centre frequency in Hz, or 'WSL<n>' taken from the chain's eigenmodes (required)."
            fwhm_s: {type: number, exclusiveMinimum: 0, default: 8.2e-4, description: "FWHM of the Gaussian amplitude envelope, s (docs/paper_notes.md 9)."}
            delay_s: {type: [number, "null"], minimum: 0, default: null, description: "Envelope centre t0, s; null = 2 FWHM. The pulse must have ended (t0 + 2 FWHM, envelope 1.5e-5 of its peak: `GaussianPulse.end_s`) within duration_s."}
      - if: {properties: {kind: {const: impact}}, required: [kind]}
        then:
          additionalProperties: false
          required: [velocity_m_per_s]
          description: "An impact (granular_wsl.physics.Impact): particle 1 starts with velocity_m_per_s toward the wall, every other particle at rest; the actuator does not move (its spring unloads and opens once u_1 > delta_a)."
          properties:
            kind: {const: impact}
            velocity_m_per_s: {type: number, exclusiveMinimum: 0, description: "Initial velocity of particle 1, m/s (toward the wall)."}
            strongly_nonlinear: *strongly_nonlinear
  model:
    type: object
    additionalProperties: false
    default: {}
    description: Parts of Eq. (4) kept. A simplified model gets a model_error report against the full one.
    properties:
      contact: {enum: [hertz, linear], default: hertz}
      damping: {type: boolean, default: true}
  damping_tau_s: {type: number, exclusiveMinimum: 0, description: "Override of the global damping_tau_s."}
  material:
    $ref: material_override.schema.yaml
  precompression_N: {type: number, exclusiveMinimum: 0, description: "Override of the chain's F0 (the chain's own, else the global one)."}
  boundary: {type: object, additionalProperties: false, properties: {k_actuator_N_per_m: {type: number, exclusiveMinimum: 0}, k_wall_N_per_m: {type: number, exclusiveMinimum: 0}}}
  solver: {type: object, description: "Overrides of the global solver settings; keys, types, ranges and method names are checked against solver.schema.yaml (granular_wsl.pipeline.config)."}
  psd: {type: object, description: "Overrides of the global psd settings."}
  wsl: {type: object, description: "Overrides of the global wsl settings."}
  paper_ref: {type: string, description: "Source label in data_ref/wsl_frequencies.csv to compare with (e.g. numerical)."}
  bloch:
    type: object
    additionalProperties: false
    default: {}
    description: "Bloch-oscillation analysis (product bloch, granular_wsl.analysis.bloch): localisation range and BO period after the pulse."
    properties:
      fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: "Energy fraction defining the localisation range."}
      f_min_hz: {type: number, exclusiveMinimum: 0, default: 100.0, description: "Lowest BO frequency searched in the energy-centre periodogram, Hz."}
      f_max_hz: {type: number, exclusiveMinimum: 0, default: 3000.0, description: "Highest BO frequency searched, Hz (well below 2 f_c)."}
      other_fractions:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        default: [0.8, 0.95]
        description: "Further energy fractions whose localisation ranges are reported (loc_first_<pct>, loc_last_<pct>), to show how the range depends on the definition."
