title: designs (Fig. 5 inverse design)
description: >
  Inverse-designed chains of Fig. 5 (granular_wsl.studies.design): a dimer whose soft contacts keep
  soft_angle_deg and whose graded (hard) contacts get the angles giving a target lower optical
  band edge f_b (Eq. 6) per unit cell, by inverting the monotonic k(alpha) of Eq. (2). Each
  design becomes results/chains/<name>.csv and can be used as a scene's chain. A design is given
  by hand (profile and its f_b values here) or is a fit to the paper's claims (a search: block,
  granular_wsl.studies.design_fit): the grid search on the linearised chain
  (results/tables/design_search_<name>.csv), then the feasible design of least mismatch to its
  paper_claim row of data_ref/fig5_claims.csv (results/tables/design_fit_<name>.csv), whose
  searched keys (graded_contacts, f_b_*_hz, soft_angle_deg when searched) the chain is built
  from; giving a searched key here as well is refused. No defaults are filled here, so that a
  design 'based_on' another inherits the parent's values (and its fit); the defaults are those
  of granular_wsl.studies.design.DesignSpec.
type: object
default: {}
additionalProperties:
  type: object
  additionalProperties: false
  properties:
    description: {type: string}
    based_on:
      type: string
      description: "Name of another design whose keys (except description, search and select) this one inherits and overrides; a design based_on a fitted design takes the fitted keys from the parent's fit and may not set them."
    profile:
      enum: [linear, quadratic]
      description: "Shape of f_b along the unit cells: linear (start -> end) or the parabola through start, mid, end."
    f_b_start_hz: {type: number, exclusiveMinimum: 0, description: "Target f_b of unit cell 1 (actuator side), Hz."}
    f_b_end_hz: {type: number, exclusiveMinimum: 0, description: "Target f_b of the last unit cell (wall side), Hz."}
    f_b_mid_hz: {type: number, exclusiveMinimum: 0, description: "quadratic only: target f_b at the middle of the chain, Hz."}
    graded_contacts:
      enum: [even, odd]
      description: "Which contacts are graded (hard): even = 2, 4, ..., 20 as in the paper's chain; odd = 1, 3, ..., 19. Default even. Fitted (not given) in a design with a search."
    soft_angle_deg: {type: number, exclusiveMinimum: 0, maximum: 90, description: "Angle of the ungraded (soft) contacts, deg. Default 90."}
    n_contacts: {type: integer, minimum: 2, multipleOf: 2, description: "Number of contacts N-1 (whole dimer cells). Default 20."}
    angle_resolution_deg:
      type: [number, "null"]
      exclusiveMinimum: 0
      maximum: 90
      description: "Round the angles to multiples of this step (paper's finest 0.3, experiment 2.5); null = exact angles."
    paper_claim:
      type: string
      description: "Row 'design' of data_ref/fig5_claims.csv: the objective of the fit (required with search: or select:) and the comparison in results/tables/bloch_oscillations.csv."
    select:
      type: object
      additionalProperties: false
      minProperties: 1
      description: >
        A constrained selection from the search of the design this one is based_on (it has no search of
        its own): the least-mismatch feasible design of that search table meeting these constraints
        (results/tables/design_fit_<name>.csv).
      properties:
        hold:
          type: array
          items: {enum: [graded_contacts, soft_angle_deg, f_b_start_hz, f_b_mid_hz, f_b_end_hz]}
          uniqueItems: true
          description: "Searched keys kept at the fitted values of the design this one is based_on; the selection runs over the other axes."
        in_band_at_wall: {type: boolean, description: "Keep the designs whose wall-end unit cell has the search's f_c inside its local optical band (Eq. 6): search column in_band_last_particle = n_contacts."}
    search:
      type: object
      additionalProperties: false
      required: [graded_contacts, f_center_hz]
      description: >
        Grid search of the fit (results/tables/design_search_<name>.csv), with the linearised chain
        (granular_wsl.analysis.bloch.modal_response) and exact angles: each profile parameter given as
        [min, max, step] in Hz. The least-mismatch feasible row is the design (design_fit_<name>.csv).
      properties:
        graded_contacts: {type: array, minItems: 1, items: {enum: [even, odd]}, description: "Graded contacts to search: even, odd or both."}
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
