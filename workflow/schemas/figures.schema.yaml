# Config section `figures`: which chain and scenes each paper figure shows, and display ranges.
type: object
additionalProperties: false
default: {}
description: Paper figures (granular_wsl.plotting); every figure is written as PNG and PDF.
properties:
  chain: {type: [string, "null"], default: null, description: "Chain (under chains:) of Figs. 1e and 2b (its angles, its band edges); null: no Figs. 1e, 2. A name that is not a chain is refused."}
  dimer_chain: {type: [string, "null"], default: null, description: "Uniform dimer chain (alternating two angles) whose k_s, k_h give the Bloch dispersion of Fig. 2a; null: no Fig. 2. Needs figures.chain."}
  psd_scene: {type: [string, "null"], default: null, description: "Chirp scene of Fig. 3 (needs products psd, wsl_peaks, experiment); null: no Figs. 3, 4. A scene without those products is refused."}
  f_range_hz:
    type: array
    items: {type: number, minimum: 0}
    minItems: 2
    maxItems: 2
    default: [5000.0, 30000.0]
    description: Frequency axis of the PSD maps, Hz (the chirp band).
  psd_decades:
    type: number
    exclusiveMinimum: 0
    default: 7.0
    description: Decades of PSD shown below the maximum (log colour scale); the chirp's optical band lies 4-6 decades below the boundary-mode peak.
  mode_shape_labels:
    type: array
    items: {type: string, pattern: "^WSL[1-9][0-9]*$"}
    default: [WSL1, WSL2]
    description: WSLs whose mode shapes make Figs. 3c-d.
  spacetime:
    type: array
    default: []
    description: Rows of Fig. 4 - a pulse scene (products spacetime, experiment) and the WSL whose peak particles mark the localisation region; [] - no Fig. 4 (config.yaml names the paper's pulse_wsl1 and pulse_wsl2). Drawn with Fig. 3 (needs figures.psd_scene).
    items:
      type: object
      additionalProperties: false
      required: [scene, label]
      properties:
        scene: {type: string}
        label: {type: string, pattern: "^WSL[1-9][0-9]*$"}
  envelope_s:
    type: number
    minimum: 0
    default: 6.0e-5
    description: Fig. 4 shows the running maximum of |v| over this window (about one period of the ~18-20 kHz carrier), s; 0 = the stored |v| blocks as they are.
  t_max_s:
    type: [number, "null"]
    exclusiveMinimum: 0
    default: null
    description: Time axis limit of Fig. 4, s (null = the whole record).
