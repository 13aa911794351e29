type: object
additionalProperties: false
default: {}
description: >
  Work-precision report (results/benchmarks/work_precision.csv + figure) and stability suite
  (results/tables/stability.csv) of granular_wsl.studies.work_precision and .stability, each on the
  problem of a scene (its chain, material, F0, boundary, damping, contact law and drive).
properties:
  work_precision:
    type: object
    additionalProperties: false
    default: {}
    properties:
      scene: {type: [string, "null"], default: null, description: "Scene whose problem (chain, material, F0, boundary, damping, contact law, drive kind and amplitude rule) the report runs on; its chirp sweeps over duration_s. null: the scene 'chirp' if defined, else the first chirp scene (by name), else the first scene."}
      chain: {type: string, description: "Chain (under chains:) that replaces the scene's chain; default the scene's own chain."}
      duration_s: {type: number, exclusiveMinimum: 0, default: 2.0e-3, description: "Simulated time, s; the chirp sweeps 5-30 kHz over it (paper chain, 0.55 N)."}
      peers_table: {type: [string, "null"], default: null, description: "CSV written by benchmarks/peers.py (the libraries a user would pick instead, side by side with ours; a different, 10 ms problem): drawn as panel (b) of the work-precision figure. null: no panel. A path that does not exist is an error."}
      long_duration_s: {type: [number, "null"], exclusiveMinimum: 0, default: 4.0e-2, description: "Length of the compiled-only 'damped_long' problem on which the default tolerance is chosen (the pipeline's longest scene, 40 ms); null: choose on the short problem."}
      repeats: {type: integer, minimum: 3, default: 3, description: "Runs per setting; wall_s is their median (the compiled path uses max(repeats, 5))."}
      target_error: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: "Relative velocity error the pipeline default must meet; the loosest compiled rtol meeting it is marked chosen_default."}
      reference_rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-13, description: "rtol = atol of the compiled reference run; its error bound is its difference to 10x this."}
      fast_rtols:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7, 3.0e-8, 1.0e-8, 1.0e-9, 1.0e-10, 1.0e-11]
        description: "Tolerances (rtol = atol) of the compiled DOP853 path."
      stiff_rtols:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        description: "Tolerances (rtol = atol) of the compiled Radau IIA (radau-numba, the stiff path) on the damped problem; [] leaves it out."
      scipy_rtols:
        type: object
        additionalProperties: false
        default: {RK45: [1.0e-5, 1.0e-7, 1.0e-9], DOP853: [1.0e-5, 1.0e-7, 1.0e-9], LSODA: [1.0e-5, 1.0e-7, 1.0e-9], Radau: [1.0e-4, 1.0e-6]}
        description: "SciPy methods (Python right-hand side) and their tolerances."
        properties:
          RK45: {type: array, items: {type: number, exclusiveMinimum: 0}}
          DOP853: {type: array, items: {type: number, exclusiveMinimum: 0}}
          LSODA: {type: array, items: {type: number, exclusiveMinimum: 0}}
          Radau: {type: array, items: {type: number, exclusiveMinimum: 0}}
          BDF: {type: array, items: {type: number, exclusiveMinimum: 0}}
          RK23: {type: array, items: {type: number, exclusiveMinimum: 0}}
      symplectic_dt_s:
        type: object
        additionalProperties: false
        default: {verlet: [1.0e-6, 5.0e-7, 2.5e-7], yoshida4: [1.0e-6, 5.0e-7, 2.5e-7]}
        description: "Fixed steps of the symplectic methods on the undamped problem, s."
        properties:
          verlet: {type: array, items: {type: number, exclusiveMinimum: 0}}
          yoshida4: {type: array, items: {type: number, exclusiveMinimum: 0}}
  compile_kernels:
    type: object
    additionalProperties: false
    default: {}
    description: >
      The jobs compile_kernels (granular_wsl.integrate.warm): each compiled integrator is called
      once, before every job that integrates, so that those jobs load numba's cache instead of
      compiling the same kernels side by side. Runs on the stability suite's scene.
    properties:
      sweep_s: {type: number, exclusiveMinimum: 0, default: 1.0e-3, description: "Chirp sweep of the warm-up drive, s (at least twice the chirp's tapers)."}
      run_s: {type: number, exclusiveMinimum: 0, default: 2.0e-5, description: "Simulated time of each warm-up call, s (a few hundred steps: the cost is the compile, not the run)."}
  stability:
    type: object
    additionalProperties: false
    default: {}
    properties:
      scene: {type: [string, "null"], default: null, description: "Scene whose problem the stiff and extreme cases vary (its chain, material, F0, boundary, damping, contact law and drive). null: as for work_precision.scene."}
      duration_s: {type: number, exclusiveMinimum: 0, default: 2.0e-3, description: "Simulated time of the non-stiff cases, s."}
      stiff_duration_s: {type: number, exclusiveMinimum: 0, default: 5.0e-4, description: "Simulated time of the stiff cases (Radau, Python right-hand side), s."}
      undamped_duration_s: {type: number, exclusiveMinimum: 0, default: 5.0e-2, description: "Length of the undamped energy-drift run, s (issue: 50 ms)."}
      undamped_sweep_s: {type: number, exclusiveMinimum: 0, default: 5.0e-3, description: "Chirp length of the undamped run; energy is measured after it."}
      rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-8, description: "Tolerance of the runs under test (rtol = atol)."}
      reference_rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-12, description: "Tolerance of the compiled reference runs."}
      stiff_reference_rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-10, description: "Tolerance of the Radau reference runs of stiff cases."}
      error_limit: {type: number, exclusiveMinimum: 0, default: 1.0e-5, description: "Pass limit of the relative velocity error (non-stiff, no gaps)."}
      stiff_error_limit: {type: number, exclusiveMinimum: 0, default: 1.0e-3, description: "Pass limit of the relative velocity error of stiff cases."}
      psd_limit: {type: number, exclusiveMinimum: 0, default: 1.0e-2, description: "Pass limit of the PSD relative L2 difference where contacts open."}
      drift_limit: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: "Pass limit of the relative energy drift of undamped runs."}
