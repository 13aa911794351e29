type: object
additionalProperties: false
default: {}
description: Time integrator for Eq. (4).
properties:
  method:
    type: string
    enum: [auto, RK45, DOP853, LSODA, Radau, BDF, RK23, dop853-numba, radau-numba, verlet, yoshida4]  # = auto + dynamics.SCIPY_METHODS + fast.FAST_METHODS + dynamics.SYMPLECTIC_METHODS (tests/test_bad_inputs.py checks)
    default: dop853-numba
    description: "auto (the stiffness test of granular_wsl.integrate.stiffness picks dop853-numba or, for a stiff chain, radau-numba), dop853-numba (compiled DOP853, granular_wsl.integrate.dop853; takes SciPy's steps exactly), radau-numba (compiled L-stable Radau IIA, SciPy's algorithm with the analytic Jacobian: stiff problems), the SciPy reference methods RK45, DOP853, LSODA, Radau, BDF, RK23 (Python right-hand side), or the fixed-step symplectic verlet / yoshida4 (undamped scenes only; need fixed_step_s)."
  rtol: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-8, description: "Relative tolerance."}
  atol: {type: number, exclusiveMinimum: 0, default: 1.0e-8, description: "Absolute tolerance relative to the drive scale (A on u, A*omega_max on v)."}
  dt_sample_s: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: "Output sampling step, s (paper 1e-6)."}
  fixed_step_s: {type: number, exclusiveMinimum: 0, description: "Step of the symplectic methods verlet / yoshida4, s (rounded down to fit the sampling step; e.g. 2.5e-7). Unused by the adaptive methods."}
  max_rel_error: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: "Accuracy target of every run: the estimated velocity error max|v - v_exact| / max|v| (the measure of results/benchmarks/work_precision.csv), estimated by a companion run at a tighter tolerance (Richardson at step 2h for verlet / yoshida4; granular_wsl.integrate.accuracy, docs/numerics.md). A run over the target is re-run at tighter rtol and atol (adaptive methods; also whenever a contact opens) or refused with the fix (fixed-step methods, or when refining does not converge). The estimate, its method, the target and any refinement are stored in the attributes of results/sims/<scene>.h5. .inf: no target (the estimate is recorded; the re-run where contacts open still happens; nothing fails)."}
