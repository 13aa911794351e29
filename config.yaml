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

damping_tau_s: 1.25e-2     # 12.5 ms; the paper prints 0.0125 ms (PAPER_NOTES 5)

contact_law:
  eccentricity: approx     # the paper's axis-ratio approximation; 'exact' solves Johnson's equation
  table_n_angles: 180

solver:
  method: DOP853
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
  paper:                   # Sec. II: {90, 5, 90, 7.5, 90, 15}, then alternating 90, 40 (PAPER_NOTES 7)
    n_particles: 21
    angles_deg: [90, 5, 90, 7.5, 90, 15, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40]
  dimer:                   # the uniform {90, 40} dimer the paper starts from (Fig. 2a)
    angles_deg: [90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40, 90, 40]

scenes:
  chirp:
    description: Fig. 3a. Linear chirp 5-30 kHz through the paper's chain; PSD map and WSL peaks.
    chain: paper
    excitation:
      kind: chirp
      f_start_hz: 5000.0
      f_end_hz: 30000.0
      sweep_s: 0.02
      amplitude: {max_force_N: 0.55}   # the paper's max transmitted force (PAPER_NOTES 11)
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

experiment:                # synthetic LDV (granular_wsl.experiment), paper Sec. II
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
  solver: {method: DOP853, rtol: 1.0e-8, atol: 1.0e-8, dt_sample_s: 1.0e-6}  # full size: dop853-numba (batch integrator)
  angle_tolerance:         # errors uniform in +-1.25 deg: the experiment's 2.5 deg resolution
    nonlinear_amplitude_m: 3.8e-9
    default: {half_widths_deg: [1.25], seeds: [0, 1], samples_per_seed: 250, nonlinear_per_seed: 1}
  amplitude:               # drive = amplitude / (linear estimate of the first contact opening)
    default: {wsl: [WSL1], drives: [0.0043, 0.3, 0.6, 0.9, 1.2]}

calibration:               # granular_wsl.calibration; experimental WSLs from data_ref/wsl_frequencies.csv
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
