type: object
additionalProperties: false
default: {}
description: >
  Analytic sensitivities of the linear chain (granular_wsl.analysis.sensitivity) and the angle
  tolerance study built on them (granular_wsl.studies.tolerance): first-order sigma against a
  Monte Carlo, and a per-contact tolerance budget for target accuracies.
properties:
  chains:
    type: object
    default: {}
    description: >
      Chains (keys of `chains` or `designs`) whose sensitivity table
      results/tables/sensitivities_<chain>.csv is built by default.
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        bo_scene:
          type: ["string", "null"]
          default: null
          description: >
            A GMSP scene on this chain (a key of `scenes`) whose pulse picks the dominant
            eigenmode pair of the BO period (bloch.bo_from_modes); null: no bo_* rows.
  budgets:
    type: object
    default: {}
    description: >
      Scenes (keys of `scenes`, GMSP excitation) opting in to the tolerance study:
      results/tables/tolerance_budget_<scene>.csv, tolerance_mc_<scene>.csv,
      tolerance_budget_check_<scene>.csv and results/figures/tolerance_budget_<scene>.png/.pdf.
    additionalProperties:
      type: object
      additionalProperties: false
      required: [targets]
      properties:
        targets:
          type: object
          minProperties: 1
          description: >
            Quantity (a `quantity` of the sensitivity table, e.g. WSL1_freq_hz, bo_period_s,
            bo_low_centre_particle) -> the accepted half-width, relative or absolute.
          additionalProperties:
            type: object
            additionalProperties: false
            properties:
              relative: {type: number, exclusiveMinimum: 0, description: "Half-width as a fraction of the nominal value (0.01: within +-1 %)."}
              absolute: {type: number, exclusiveMinimum: 0, description: "Half-width in the quantity's units (particles for *_centre_particle)."}
        monte_carlo_quantities:
          type: array
          items: {type: string}
          default: []
          description: "Quantities compared first-order vs Monte Carlo besides the targets (e.g. WSL1_centre_particle)."
  monte_carlo:
    type: object
    additionalProperties: false
    default: {}
    description: First-order sigma against sampled chains (eigen-decompositions only).
    properties:
      sigmas_deg:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [0.01, 0.03, 0.1, 0.2, 0.3, 0.5, 0.7217, 1.0, 1.5]
        description: "Angle-error standard deviations, deg; errors uniform in +-sqrt(3) sigma (0.7217: the sweep's +-1.25 deg). sqrt(3) sigma must stay below the smallest angle."
      samples: {type: integer, minimum: 10, default: 400, description: "Sampled chains per sigma (the same draws scaled for every sigma)."}
      seed: {type: integer, minimum: 0, default: 13, description: "numpy default_rng seed of the draws."}
      agree_rel: {type: number, exclusiveMinimum: 0, default: 0.1, description: "The two sigmas agree when |MC / first order - 1| <= this + 2 standard errors of the MC sigma."}
  budget:
    type: object
    additionalProperties: false
    default: {}
    description: How the tolerance of each contact is allocated (studies.tolerance docstring).
    properties:
      allocation:
        enum: [sensitivity_weighted, equal]
        default: sensitivity_weighted
        description: "sensitivity_weighted: t_j ~ |dQ/d alpha_j|^(-2/3), least total setting effort; equal: one tolerance for all contacts."
      coverage: {type: number, exclusiveMinimum: 0, default: 2.0, description: "Coverage factor k: the target half-width is k first-order sigmas (2: ~95 % of chains)."}
      max_tolerance_deg: {type: number, exclusiveMinimum: 0, default: 5.0, description: "Largest tolerance granted to any contact, deg (also capped at half the contact's angle)."}
      check_samples: {type: integer, minimum: 10, default: 2000, description: "Sampled chains checking the allocated tolerances against the targets."}
      seed: {type: integer, minimum: 0, default: 14, description: "numpy default_rng seed of the budget check."}
  robust_design:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Robust Fig. 5 design (granular_wsl.studies.robust_design): for each family and angle
      resolution r, the design of the family's search grid whose rounded chain meets the paper's
      claim and whose T_B and localisation range deviate least from it under errors uniform in
      +-r/2 (first-order objective, Monte Carlo screen), against the current fit under the same
      Monte Carlo: results/tables/robust_design.csv, robust_design_objective.csv and
      results/figures/robust_design.png/.pdf.
    properties:
      families:
        type: array
        items: {type: string}
        default: []
        description: "Designs (keys of `designs`) with a `search` block and a `paper_claim`; [] (default) builds nothing. config.yaml names the paper's two: [linear, quadratic]."
      resolutions_deg:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 10}
        default: [0.3, 2.5]
        description: "Angle resolutions r, deg: angles rounded to multiples of r, then set with errors uniform in +-r/2."
      samples: {type: integer, minimum: 10, default: 600, description: "Evaluation Monte Carlo: chains per (design, resolution), the same draws for every design."}
      seed: {type: integer, minimum: 0, default: 15, description: "numpy default_rng seed of the evaluation draws (the bootstrap uses seed + 1)."}
      screen_top_k: {type: integer, minimum: 1, default: 8, description: "Candidates of least first-order objective screened by a Monte Carlo."}
      screen_samples: {type: integer, minimum: 10, default: 100, description: "Chains per screened candidate."}
      screen_seed: {type: integer, minimum: 0, default: 16, description: "Seed of the screening draws; must differ from seed (the gain is measured on draws that did not choose the design)."}
      bootstrap: {type: integer, minimum: 10, default: 200, description: "Paired-bootstrap resamples behind the gain's standard error."}
      period_weight: {type: number, exclusiveMinimum: 0, default: 0.05, description: "Relative T_B error worth one particle of range in the objective (as design.claim_mismatch); also the +-5 % tolerance on T_B."}
      refine:
        type: ["object", "null"]
        additionalProperties: false
        required: [span_hz, points]
        default: null
        description: >
          A finer local grid around the current fit added to the candidates: each f_b parameter of
          the fit on `points` values across +-`span_hz` (graded contacts and soft angle kept); null:
          the search grid only.
        properties:
          span_hz: {type: number, minimum: 0, description: "Half-width of the local grid around the fit's f_b values, Hz."}
          points: {type: integer, minimum: 1, description: "Values per f_b parameter (a quadratic design has three: points^3 candidates)."}
