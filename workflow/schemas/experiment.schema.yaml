# Config section `experiment`: the synthetic laser Doppler vibrometer (granular_wsl.studies.experiment)
# and the optional real recordings that replace it.
type: object
additionalProperties: false
default: {}
description: >
  Synthetic LDV measurement of a scene's simulated velocities (paper Sec. II): one acquisition per
  particle, beam at beam_angle_deg from the chain axis, additive white noise, optional trigger
  jitter. Scenes opt in with `experiment` in their products.
properties:
  beam_angle_deg:
    type: number
    minimum: 0
    exclusiveMaximum: 90
    default: 45.0
    description: Angle between the LDV beam and the chain axis, degrees (paper 45). The beam sees v cos(angle).
  sampling_rate_hz:
    type: number
    exclusiveMinimum: 0
    default: 5.0e+5
    description: LDV sampling rate, Hz. Below the simulation's rate a zero-phase anti-alias filter at 0.45 f_s is applied first.
  record_length_s:
    type: [number, "null"]
    exclusiveMinimum: 0
    default: null
    description: Length of each acquisition after the trigger, s; null = the whole simulated record (less 6 jitter sigmas).
  noise_mode:
    enum: [none, floor, snr]
    default: snr
    description: "none: no noise; floor: white noise of rms noise_floor_m_per_s on v_beam; snr: rms set from the chain-wide mean-square beam velocity and snr_db."
  noise_floor_m_per_s:
    type: number
    minimum: 0
    default: 0.0
    description: Per-sample rms of the beam-velocity noise, m/s (noise_mode floor). Its PSD level is 2 sigma^2 / f_s.
  snr_db:
    type: number
    default: 20.0
    description: Chain-wide signal-to-noise power ratio in dB (noise_mode snr).
  trigger_jitter_s:
    type: number
    minimum: 0
    default: 2.0e-7
    description: Standard deviation of each acquisition's trigger delay against the actuation signal, s (0 = perfect sync).
  seed:
    type: integer
    minimum: 0
    default: 20180611
    description: Seed; acquisition j draws from numpy.random.default_rng([seed, j]).
  anti_alias:
    type: boolean
    default: true
    description: Low-pass the simulated velocity at 0.45 f_s before resampling to a lower LDV rate.
  recordings:
    type: object
    default: {}
    additionalProperties: {type: string}
    description: >
      scene -> folder of real LDV recordings in format granular-wsl-ldv/1 (manifest.csv + one CSV
      per particle, see granular_wsl.pipeline.recordings); the key names a scene whose products include experiment. A listed scene uses these instead of the synthetic
      recordings; PSD, WSL peaks, mode shapes, space-time maps and the comparison follow unchanged.
  match_rel_distance:
    type: number
    exclusiveMinimum: 0
    default: 0.15
    description: An experimental WSL pairs with a simulated one that shares a peak particle and lies within this fraction of its frequency (same label first, else nearest; the paper's shifts are <= 12 %).
  noise_sweep:
    type: object
    additionalProperties: false
    default: {}
    description: Sweep of the noise level to find where WSL peak picking fails.
    properties:
      scene: {type: [string, "null"], default: null, description: "Scene whose simulation is measured (needs the product wsl_peaks; config.yaml names the paper's chirp); null: no noise sweep. Another scene is refused."}
      snr_db:
        type: array
        minItems: 2
        items: {type: number}
        default: [40.0, 20.0, 10.0, 5.0, 0.0, -5.0, -10.0, -15.0, -20.0]
        description: SNR levels in dB (noise_mode snr), best to worst.
      seeds:
        type: integer
        minimum: 1
        default: 5
        description: Noise draws per level (seeds seed, seed+1, ...).
      freq_tol_bins:
        type: number
        exclusiveMinimum: 0
        default: 1.0
        description: A WSL counts as recovered when within this many frequency bins of the simulation's and on the same peak particles.
