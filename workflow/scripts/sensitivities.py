"""Rule sensitivities: analytic derivatives of the chain's WSL frequencies and centres, local
band edges (Eq. 6) and BO period w.r.t. every contact angle and F0, E, nu, rho, k_a, k_e."""
from granular_wsl.analysis.sensitivity import sensitivity_table, wsl_modes
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.physics.chain import chain_from_table
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import excitation_shape

log = script_logger(snakemake)
p = snakemake.params
t = read_csv(snakemake.input.chain)
mat = Material.from_config(p.material)
chain = chain_from_table(snakemake.wildcards.chain, t["angle_deg"], t["beta"], mat.mass,
                         float(p.precompression_N), Boundary.from_config(p.boundary))
crit = WSLCriteria(**p.wsl)
exc = None
if p.bo_scene is not None:  # the scene's pulse, centred at its WSL label if it names one
    modes = eigenmodes(chain)
    exc = excitation_shape(p.bo_scene, {w: modes.freq_hz[i] for w, i in wsl_modes(chain, modes, crit).items()})
table = sensitivity_table(chain, mat, p.eccentricity, crit, exc)
write_csv(snakemake.output.table, table)
ang = table[table.parameter == "angle_deg"].assign(a=lambda d: d.derivative.abs())
top = ang.loc[ang.groupby("quantity")["a"].idxmax(), ["quantity", "value", "contact", "derivative"]]
log.info("%s: %d rows; largest angle derivative per quantity:\n%s", chain.name, len(table), top.to_string())
