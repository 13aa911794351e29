"""Rule simulate / simulate_full_model: integrate Eq. (4) for a scene, write results/sims/<scene>.h5.
A pulse centred at a 'WSL<n>' label runs at that WSL of the scene's eigenmodes (as rule wsl_eigen
finds it, to the 12 digits its table records)."""
from granular_wsl.analysis.wsl import WSLCriteria, pick_wsl_from_modes
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.pipeline.io import read_csv, write_simulation
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.pipeline.simulation import full_model_scene, run_scene

log = script_logger(snakemake)
sc = snakemake.params.scene
if hasattr(snakemake.params, "full_model_tau_s"):
    sc = full_model_scene(sc, float(snakemake.params.full_model_tau_s))
table = read_csv(snakemake.input.chain)
wsl_freqs = None
if isinstance(sc["excitation"].get("f_center_hz"), str):
    chain = chain_for_scene(sc, table)
    peaks = pick_wsl_from_modes(eigenmodes(chain), local_band_edges(chain), WSLCriteria(**sc["wsl"]))
    wsl_freqs = {p.label: float(f"{p.freq_hz:.12g}") for p in peaks}
sim, attrs = run_scene(sc, table, wsl_freqs)
write_simulation(snakemake.output.sim, sim, {**attrs, **provenance(sc)})
log.info("%s: %s, %d steps, %d rhs, %.2f s wall, max wall force %.4g N, amplitude %.4g m",
         sc["scene"], sim.solver, sim.n_steps, sim.n_rhs, sim.wall_time_s,
         attrs["max_transmitted_force_N"], attrs["amplitude_m"])
log.info("%s: velocity error estimate %.3g (target max_rel_error %g; %s); routing: %s", sc["scene"],
         sim.error_estimate, attrs["max_rel_error"], sim.error_method, sim.routing)
