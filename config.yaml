# granular-wsl configuration: the paper's chain and scenes (Shi et al., J. Appl. Phys. 2018).
# SI units throughout. Every key is described in workflow/schemas/config.schema.yaml.
# Numbers in scientific notation need a dot and a signed exponent: 7.2e+10, not 72e9.

material:            # fused quartz cylinders, paper Sec. II
  density: 2187.0          # kg/m^3
  youngs_modulus: 7.2e+10  # Pa
  poisson_ratio: 0.17
  radius: 9.0e-3           # m
  height: 1.8e-2           # m

precompression_N: 100.0    # F0

boundary:                  # linear end springs, Eqs. (6a)/(6b)
  k_actuator_N_per_m: 4.2e+7
  k_wall_N_per_m: 1.5e+8

damping_tau_s: 1.25e-2     # 12.5 ms; the paper prints 0.0125 ms (docs/paper_notes.md 5)

contact_law:
  eccentricity: approx     # the paper's axis-ratio approximation; 'exact' solves Johnson's equation
  table_n_angles: 180

solver:
  method: dop853-numba     # compiled DOP853 (granular_wsl.integrate.dop853), SciPy-identical steps; rtol 1e-8 from work_precision.csv
  rtol: 1.0e-8
  atol: 1.0e-8
  dt_sample_s: 1.0e-6      # the paper's sampling step

psd:
  window: hann
  nperseg: null            # one periodogram over the whole record: resolution 1/T
  t_start_s: 0.0
  f_max_hz: 50000.0

wsl:
  max_participation: 4.0
  amplitude_fraction: 0.5
  prominence_decades: 0.5

chains:
  paper:                   # Sec. II: {90, 5, 90, 7.5, 90, 15}, then alternating 90, 40 (docs/paper_notes.md 7)
    n_particles: 21
    angles_deg: [90, 5, 90, 7.5, 90, 15, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40]
  dimer:                   # the uniform {90, 40} dimer the paper starts from (Fig. 2a)
    angles_deg: [90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40]

designs:                   # Fig. 5 inverse design (granular_wsl.studies.design, design_fit; designs.schema.yaml).
  # The paper gives no angles (docs/paper_notes.md 10). A design with a search: block is a fit to the
  # paper's claims: rule design_search evaluates its grid on the linearised chain (f_c = 18 kHz) ->
  # results/tables/design_search_<design>.csv, and rule design_fit picks the feasible design of least
  # mismatch to its paper_claim row of data_ref/fig5_claims.csv -> results/tables/design_fit_<design>.csv.
  # The searched keys (graded_contacts, f_b_*_hz, soft_angle_deg when searched) come from that file and
  # may not be given here. Not in the fit: the rounded variants (_r03, _r25), the in-band variant
  # (a constrained selection), and the nonlinear Hertz contacts of the BO scenes.
  linear:
    description: >
      Linear f_b tilt, fitted to the paper's 10-21 / 2.43 ms (results/tables/design_fit_linear.csv).
      In the fitted design 18 kHz lies below the local optical band everywhere (the BO is fed by
      the pulse's spectral tail at 19.2-19.6 kHz).
    profile: linear
    angle_resolution_deg: null
    paper_claim: linear
    search:
      graded_contacts: [even, odd]
      soft_angle_deg: [90.0, 60.0, 40.0]
      f_b_start_hz: [19000.0, 21000.0, 250.0]
      f_b_end_hz: [17000.0, 20000.0, 250.0]
      f_center_hz: 18000.0
  linear_inband:
    description: >
      Best linear design with 18 kHz inside the local optical band (Eq. 6) at the wall end: the
      linear fit with only its wall-end f_b re-selected, the least-mismatch design of the linear
      search whose wall-end cell has f_c in band (results/tables/design_fit_linear_inband.csv).
    based_on: linear
    select: {in_band_at_wall: true, hold: [graded_contacts, soft_angle_deg, f_b_start_hz]}
  linear_r03: {based_on: linear, angle_resolution_deg: 0.3, description: "linear, angles rounded to 0.3 deg (the paper's finest step)"}
  linear_r25: {based_on: linear, angle_resolution_deg: 2.5, description: "linear, angles rounded to 2.5 deg (the experiment's resolution)"}
  quadratic:
    description: >
      Quadratic f_b profile (start, middle, end), fitted to the paper's 7-15 / 1.56 ms over soft
      contacts at 60 and 40 deg (results/tables/design_fit_quadratic.csv). In the fitted design
      18 kHz lies below the local optical band everywhere, as for the linear design.
    profile: quadratic
    angle_resolution_deg: null
    paper_claim: quadratic
    search:
      graded_contacts: [even, odd]
      soft_angle_deg: [60.0, 40.0]
      f_b_start_hz: [18000.0, 24000.0, 1000.0]
      f_b_mid_hz: [15000.0, 19000.0, 1000.0]
      f_b_end_hz: [18000.0, 24000.0, 1000.0]
      f_center_hz: 18000.0
  quadratic_soft90:
    description: >
      Quadratic design with the paper chain's 90 deg soft contacts, fitted to the paper's 7-15 /
      1.56 ms (results/tables/design_fit_quadratic_soft90.csv); with 90 deg soft contacts the
      range and the period cannot both be met (docs/results.md, Fig. 5).
    profile: quadratic
    soft_angle_deg: 90.0
    angle_resolution_deg: null
    paper_claim: quadratic
    search:
      graded_contacts: [even, odd]
      f_b_start_hz: [20000.0, 24500.0, 500.0]
      f_b_mid_hz: [15000.0, 18000.0, 500.0]
      f_b_end_hz: [19000.0, 22500.0, 500.0]
      f_center_hz: 18000.0
  quadratic_r03: {based_on: quadratic, angle_resolution_deg: 0.3, description: "quadratic, angles rounded to 0.3 deg"}
  quadratic_r25: {based_on: quadratic, angle_resolution_deg: 2.5, description: "quadratic, angles rounded to 2.5 deg"}

scenes:
  chirp:
    description: Fig. 3a. Linear chirp 5-30 kHz through the paper's chain; PSD map and WSL peaks.
    chain: paper
    excitation:
      kind: chirp
      f_start_hz: 5000.0
      f_end_hz: 30000.0
      sweep_s: 0.02
      amplitude: {max_force_N: 0.55}   # the paper's max transmitted force (docs/paper_notes.md 11)
    duration_s: 0.04                    # 20 ms sweep + 20 ms ring-down: resolution 25 Hz
    products: [eigen, psd, wsl_peaks, experiment]
    paper_ref: numerical
  pulse_wsl1:
    description: Fig. 4a. GMSP (FWHM 0.82 ms) centred at WSL1 of the paper's chain.
    chain: paper
    # Driven by displacement: energy at a WSL stays near the actuator, so a target wall force
    # would call for a huge drive. 3.8e-9 m is the chirp scene's amplitude (0.55 N at the wall).
    excitation: {kind: gmsp, f_center_hz: WSL1, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.01
    products: [spacetime, experiment]
  pulse_wsl2:
    description: Fig. 4c. GMSP centred at WSL2.
    chain: paper
    excitation: {kind: gmsp, f_center_hz: WSL2, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.01
    products: [spacetime, experiment]
  chirp_tau_printed:
    description: The chirp scene with the paper's printed tau = 0.0125 ms (Q ~ 1.6) - what it would give.
    chain: paper
    damping_tau_s: 1.25e-5
    excitation:
      kind: chirp
      sweep_s: 0.02
      amplitude: {max_force_N: 0.55}
      # so damped a chain needs 0.12 mm of drive (56x the smallest static overlap) for 0.55 N in the
      # linear estimate: contacts open and the wall sees ~124 N. That is what the printed tau gives.
      strongly_nonlinear: true
    duration_s: 0.04
    products: [psd, wsl_peaks]
  chirp_linearised:
    description: The chirp scene with linearised contacts (Eq. 5 + damping); model_error reports what that costs.
    chain: paper
    model: {contact: linear}
    excitation:
      kind: chirp
      sweep_s: 0.02
      amplitude: {max_force_N: 0.55}
    duration_s: 0.04
    products: [psd, wsl_peaks, model_error]
  # Fig. 5: tailored Bloch oscillations on the designed chains (designs:), f_c = 18 kHz.
  chirp_linear:
    description: Fig. 5a. Chirp 5-30 kHz through the linear design; PSD map.
    chain: linear
    excitation: {kind: chirp, sweep_s: 0.02, amplitude: {max_force_N: 0.55}}
    duration_s: 0.04
    products: [psd, fig5]
  chirp_quadratic:
    description: Fig. 5b. Chirp 5-30 kHz through the quadratic design; PSD map.
    chain: quadratic
    excitation: {kind: chirp, sweep_s: 0.02, amplitude: {max_force_N: 0.55}}
    duration_s: 0.04
    products: [psd, fig5]
  bo_linear:
    description: Fig. 5c. GMSP at 18 kHz (FWHM 0.82 ms) into the linear design; BO table row.
    chain: linear
    excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.03                    # 26.7 ms after the pulse: BO period resolution ~0.1 ms
    products: [bloch, fig5]
  bo_quadratic:
    description: Fig. 5d. GMSP at 18 kHz into the quadratic design; BO table row.
    chain: quadratic
    excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.03
    products: [bloch, fig5]
  bo_quadratic_soft90:
    description: GMSP at 18 kHz into the best quadratic design with 90 deg soft contacts.
    chain: quadratic_soft90
    excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.03
    products: [bloch]
  bo_linear_inband:
    description: GMSP at 18 kHz into the best linear design with 18 kHz inside the local band.
    chain: linear_inband
    excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}
    duration_s: 0.03
    products: [bloch]
  bo_linear_r03: {description: "Angle resolution 0.3 deg, linear design.", chain: linear_r03, excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}, duration_s: 0.03, products: [bloch]}
  bo_linear_r25: {description: "Angle resolution 2.5 deg, linear design.", chain: linear_r25, excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}, duration_s: 0.03, products: [bloch]}
  bo_quadratic_r03: {description: "Angle resolution 0.3 deg, quadratic design.", chain: quadratic_r03, excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}, duration_s: 0.03, products: [bloch]}
  bo_quadratic_r25: {description: "Angle resolution 2.5 deg, quadratic design.", chain: quadratic_r25, excitation: {kind: gmsp, f_center_hz: 18000.0, fwhm_s: 8.2e-4, amplitude: {displacement_m: 3.8e-9}}, duration_s: 0.03, products: [bloch]}

numerics:                  # granular_wsl.studies.work_precision and .stability: work-precision report + stability suite (numerics.schema.yaml)
  work_precision:
    duration_s: 2.0e-3     # paper chain, 5-30 kHz chirp over 2 ms, 0.55 N
    peers_table: workflow/data/peers.csv  # benchmarks/peers.py's table: panel (b) of the figure
    long_duration_s: 4.0e-2  # compiled path only, 40 ms (the longest scene): the default is chosen here
    repeats: 3             # wall_s = median of 3 runs
    target_error: 1.0e-6   # the default tolerance is the loosest compiled rtol meeting this
    reference_rtol: 1.0e-13
    fast_rtols: [1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7, 3.0e-8, 1.0e-8, 1.0e-9, 1.0e-10, 1.0e-11]
    stiff_rtols: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]   # radau-numba, the compiled stiff path
    scipy_rtols:
      RK45: [1.0e-5, 1.0e-7, 1.0e-9]
      DOP853: [1.0e-5, 1.0e-7, 1.0e-9]
      LSODA: [1.0e-5, 1.0e-7, 1.0e-9]
      Radau: [1.0e-4, 1.0e-6]
    symplectic_dt_s:
      verlet: [1.0e-6, 5.0e-7, 2.5e-7]
      yoshida4: [1.0e-6, 5.0e-7, 2.5e-7]
  stability:
    duration_s: 2.0e-3
    stiff_duration_s: 5.0e-4
    undamped_duration_s: 5.0e-2  # 50 ms undamped: energy drift
    undamped_sweep_s: 5.0e-3
    rtol: 1.0e-8
    reference_rtol: 1.0e-12
    stiff_reference_rtol: 1.0e-10
    error_limit: 1.0e-5
    stiff_error_limit: 1.0e-3
    psd_limit: 1.0e-2
    drift_limit: 1.0e-6

experiment:                # synthetic LDV (granular_wsl.studies.experiment), paper Sec. II
  beam_angle_deg: 45.0     # beam from the chain axis; the 1D model has only the axial velocity, seen as v cos(45 deg)
  sampling_rate_hz: 5.0e+5
  record_length_s: null    # null = the whole simulated record
  noise_mode: snr          # none | floor (noise_floor_m_per_s) | snr (snr_db, chain-wide)
  snr_db: 20.0
  trigger_jitter_s: 2.0e-7 # rms trigger delay of each acquisition against the actuation signal
  seed: 20180611
  recordings: {}           # scene: folder of real recordings (manifest.csv + particle CSVs) replacing the synthetic ones
  noise_sweep:
    scene: chirp
    snr_db: [40.0, 20.0, 10.0, 5.0, 0.0, -5.0, -10.0, -15.0, -20.0]
    seeds: 5

figures:                   # paper figures, PNG + PDF under results/figures/
  chain: paper
  dimer_chain: dimer
  psd_scene: chirp
  f_range_hz: [5000.0, 30000.0]
  spacetime: [{scene: pulse_wsl1, label: WSL1}, {scene: pulse_wsl2, label: WSL2}]

sweeps:                    # studies beyond the paper as Snakemake Paramspaces (workflow/rules/studies.smk)
  full_size: false         # true: the `full` grids of workflow/schemas/sweeps.schema.yaml (thousands of chains)
  chain: paper
  gmsp_fwhm_s: 8.2e-4
  ringdown_s: 4.0e-3       # ring-down record after the pulse: 250 Hz bins, refined by a parabola
  solver: {method: dop853-numba, rtol: 1.0e-8, atol: 1.0e-8, dt_sample_s: 1.0e-6}  # the amplitude sweep; SciPy DOP853 gives the same rows to 8e-8, 10x below their solver error (docs/performance.md)
  angle_tolerance:         # Monte Carlo, errors uniform in +-1.25 deg (the experiment's 2.5 deg resolution); ceil(n_samples / batch_size) jobs per half-width
    nonlinear_amplitude_m: 3.8e-9
    solver: {method: dop853-numba, rtol: 1.0e-8, atol: 1.0e-8, dt_sample_s: 1.0e-6}  # the nonlinear chains, one simulate_batch call per job
    lanes: 1               # each run its own step: the tables do not depend on batch_size (16: up to 3x cheaper; they do at rtol level)
    default: {half_widths_deg: [1.25], seed: 0, n_samples: 500, batch_size: 250, nonlinear_every: 250}
  amplitude:               # drive = amplitude / (linear estimate of the first contact opening)
    default: {wsl: [WSL1], drives: [0.0043, 0.3, 0.6, 0.9, 1.2]}

calibration:               # granular_wsl.studies.calibration; experimental WSLs from data_ref/wsl_frequencies.csv
  angle_half_width_deg: 1.25
  sigma_floor_hz: 25.0
  synthetic:
    noise_hz: 20.0
    seed: 1
    cases:
      - {name: synthetic_all_modes, observable: all, free: [youngs_modulus, exponent, k_actuator, k_wall],
         truth: {youngs_modulus: 7.92e+10, exponent: 1.4, k_actuator: 5.46e+7, k_wall: 1.2e+8}}
      - {name: synthetic_wsl_stiffening, observable: wsl, free: [stiffening], truth: {stiffening: 1.2}}
      - {name: synthetic_wsl_exponent, observable: wsl, free: [exponent], truth: {exponent: 1.6}}
      - {name: synthetic_wsl_modulus_exponent, observable: wsl, free: [youngs_modulus, exponent],
         truth: {youngs_modulus: 8.64e+10, exponent: 1.45}}
  experiment:
    hypotheses:
      - {name: modulus, free: [youngs_modulus]}
      - {name: stiffening, free: [stiffening]}
      - {name: exponent, free: [exponent]}
      - {name: modulus_exponent, free: [youngs_modulus, exponent]}

claims:                    # results/tables/claims.csv; the paper's values come from data_ref/
  gravity_m_per_s2: 9.80665
  scene: chirp
  q_frequency_hz: 20000.0

sensitivity:               # analytic sensitivities and angle tolerances (sensitivity.schema.yaml)
  chains:                  # results/tables/sensitivities_<chain>.csv
    paper: {bo_scene: pulse_wsl1}   # T_B from the pair the WSL1 pulse excites (WSL1-WSL2)
    linear: {bo_scene: bo_linear}   # Fig. 5 linear design, 18 kHz GMSP
  budgets:                 # scenes opting in: tolerance budget, first-order vs Monte Carlo, figure
    pulse_wsl1:
      targets:
        WSL1_freq_hz: {relative: 0.01}
        WSL2_freq_hz: {relative: 0.01}
        WSL3_freq_hz: {relative: 0.01}
        bo_period_s: {relative: 0.05}
      monte_carlo_quantities: [WSL1_centre_particle, WSL2_centre_particle, WSL3_centre_particle]
    bo_linear:             # Fig. 5c: the BO period and where its two modes sit
      targets:
        bo_period_s: {relative: 0.05}
        bo_low_centre_particle: {absolute: 1.0}
        bo_high_centre_particle: {absolute: 1.0}
  monte_carlo:
    sigmas_deg: [0.01, 0.03, 0.1, 0.2, 0.3, 0.5, 0.7217, 1.0, 1.5]
    samples: 400
    seed: 13
    agree_rel: 0.1
  budget:
    allocation: sensitivity_weighted
    coverage: 2.0
    max_tolerance_deg: 5.0
    check_samples: 2000
    seed: 14
  robust_design:           # Fig. 5 robust design (granular_wsl.studies.robust_design): results/tables/robust_design.csv
    families: [linear, quadratic]   # designs with a search block and a paper_claim
    resolutions_deg: [0.3, 2.5]     # the paper's finest angle step and the experiment's resolution
    samples: 600           # evaluation Monte Carlo: chains per (design, resolution), the same draws for all designs
    seed: 15
    screen_top_k: 8        # first-order best candidates screened by a Monte Carlo
    screen_samples: 100
    screen_seed: 16        # differs from seed: the gain is measured on draws that did not choose the design
    bootstrap: 200         # paired-bootstrap resamples of the gain's standard error
    period_weight: 0.05    # relative T_B error worth one particle of range (as design.claim_mismatch)
    refine: {span_hz: 500.0, points: 11}  # finer local grid (100 Hz steps) around the fit, besides the search grid; null: grid only
