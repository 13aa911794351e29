type: object
additionalProperties: false
minProperties: 1
description: >
  Material of one chain (chains.<name>.material) or one scene (scenes.<name>.material): any of the
  keys of the global material section, merged over it (the global material, then the chain's, then
  the scene's). A chain with its own material has its own tables (results/chains/<name>.csv), so a
  steel and a quartz chain run side by side.
properties:
  density: {type: number, exclusiveMinimum: 0, description: "rho in kg/m^3."}
  youngs_modulus: {type: number, exclusiveMinimum: 0, description: "E in Pa (write 2.0e+11, not 2e11)."}
  poisson_ratio: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, description: "nu, in (-1, 0.5)."}
  radius: {type: number, exclusiveMinimum: 0, description: "R in m."}
  height: {type: number, exclusiveMinimum: 0, description: "H in m."}
