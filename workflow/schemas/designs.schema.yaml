title: designs (Fig. 5 inverse design)
description: >
  Inverse-designed chains of Fig. 5 (granular_wsl.studies.design): a dimer whose soft contacts keep
  soft_angle_deg and whose graded (hard) contacts get the angles giving a target lower optical
  band edge f_b (Eq. 6) per unit cell, by inverting the monotonic k(alpha) of Eq. (2). Each
  design becomes results/chains/<name>.csv and can be used as a scene's chain. No defaults are
  filled here, so that a design 'based_on' another inherits the parent's values; the defaults
  are those of granular_wsl.studies.design.DesignSpec.
type: object
default: {}
additionalProperties:
  type: object
  additionalProperties: false
  properties:
    description: {type: string}
    based_on:
      type: string
      description: Name of another design whose keys (except description and search) this one inherits and overrides.
    profile:
      enum: [linear, quadratic]
      description: "Shape of f_b along the unit cells: linear (start -> end) or the parabola through start, mid, end."
    f_b_start_hz: {type: number, exclusiveMinimum: 0, description: "Target f_b of unit cell 1 (actuator side), Hz."}
    f_b_end_hz: {type: number, exclusiveMinimum: 0, description: "Target f_b of the last unit cell (wall side), Hz."}
    f_b_mid_hz: {type: number, exclusiveMinimum: 0, description: "quadratic only: target f_b at the middle of the chain, Hz."}
    graded_contacts:
      enum: [even, odd]
      description: "Which contacts are graded (hard): even = 2, 4, ..., 20 as in the paper's chain; odd = 1, 3, ..., 19. Default even."
    soft_angle_deg: {type: number, exclusiveMinimum: 0, maximum: 90, description: "Angle of the ungraded (soft) contacts, deg. Default 90."}
    n_contacts: {type: integer, minimum: 2, multipleOf: 2, description: "Number of contacts N-1 (whole dimer cells). Default 20."}
    angle_resolution_deg:
      type: [number, "null"]
      exclusiveMinimum: 0
      maximum: 90
      description: "Round the angles to multiples of this step (paper's finest 0.3, experiment 2.5); null = exact angles."
    paper_claim:
      type: string
      description: "Row 'design' of data_ref/fig5_claims.csv to compare with in results/tables/bloch_oscillations.csv."
    search:
      type: object
      additionalProperties: false
      required: [graded_contacts, f_center_hz]
      description: >
        Grid search behind the chosen parameters (results/tables/design_search_<name>.csv), with the
        linearised chain (granular_wsl.analysis.bloch.modal_response): each profile parameter given as
        [min, max, step] in Hz.
      properties:
        graded_contacts: {type: array, minItems: 1, items: {enum: [even, odd]}}
        soft_angle_deg:
          type: array
          minItems: 1
          items: {type: number, exclusiveMinimum: 0, maximum: 90}
          description: "Soft-contact angles to search, deg (default: the design's own soft_angle_deg)."
        f_b_start_hz: &range
          type: array
          minItems: 3
          maxItems: 3
          items: {type: number, exclusiveMinimum: 0}
          description: "[min, max, step] in Hz"
        f_b_end_hz: *range
        f_b_mid_hz: *range
        f_center_hz: {type: number, exclusiveMinimum: 0, description: "GMSP centre frequency, Hz."}
        fwhm_s: {type: number, exclusiveMinimum: 0, default: 8.2e-4, description: "GMSP FWHM, s."}
        duration_s: {type: number, exclusiveMinimum: 0, default: 0.03, description: "Record length, s."}
        dt_s: {type: number, exclusiveMinimum: 0, default: 1.0e-5, description: "Sampling step of the energy record, s."}
        fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: "Energy fraction defining the localisation range."}
