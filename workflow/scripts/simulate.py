"""Rule simulate / simulate_full_model: integrate Eq. (4) for a scene, write results/sims/<scene>.h5."""
from granular_wsl.pipeline.io import read_csv, write_simulation
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.simulation import full_model_scene, run_scene

log = script_logger(snakemake)
sc = snakemake.params.scene
if hasattr(snakemake.params, "full_model_tau_s"):
    sc = full_model_scene(sc, float(snakemake.params.full_model_tau_s))
wsl_freqs = None
if "wsl" in snakemake.input.keys():
    w = read_csv(snakemake.input.wsl)
    wsl_freqs = dict(zip(w["label"], w["freq_hz"]))
sim, attrs = run_scene(sc, read_csv(snakemake.input.chain), wsl_freqs)
write_simulation(snakemake.output.sim, sim, {**attrs, **provenance(sc)})
log.info("%s: %s, %d steps, %d rhs, %.2f s wall, max wall force %.4g N, amplitude %.4g m",
         sc["scene"], sim.solver, sim.n_steps, sim.n_rhs, sim.wall_time_s,
         attrs["max_transmitted_force_N"], attrs["amplitude_m"])
log.info("%s: velocity error estimate %.3g (target max_rel_error %g; %s); routing: %s", sc["scene"],
         sim.error_estimate, attrs["max_rel_error"], sim.error_method, sim.routing)
