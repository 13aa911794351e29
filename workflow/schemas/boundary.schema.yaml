type: object
additionalProperties: false
required: [k_actuator_N_per_m, k_wall_N_per_m]
description: Linear end springs of Eqs. (6a)/(6b).
properties:
  k_actuator_N_per_m: {type: number, exclusiveMinimum: 0, description: "k_a, actuator-particle 1 (paper 4.2e+7)."}
  k_wall_N_per_m: {type: number, exclusiveMinimum: 0, description: "k_e, particle N-force sensor (paper 1.5e+8)."}
