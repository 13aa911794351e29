type: object
additionalProperties: false
default: {}
description: Claim audit (results/tables/claims.csv); the paper's values come from data_ref/.
properties:
  gravity_m_per_s2: {type: number, minimum: 0, default: 9.80665, description: "g for the gravity option, m/s^2."}
  scene: {type: ["string", "null"], default: null, description: "Scene whose simulation gives the max transmitted force (a key of `scenes`); null (default): no claim audit. Needs sweeps.chain."}
  q_frequency_hz: {type: number, exclusiveMinimum: 0, default: 20000.0, description: "Frequency at which Q = omega tau is evaluated for the tau misprint, Hz."}
  consistent_rel_tol: {type: number, exclusiveMinimum: 0, default: 0.1, description: "|recomputed/paper - 1| below which a number is 'confirmed'."}
