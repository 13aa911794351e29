"""Rule claims: the paper's quantitative claims (data_ref/) beside what the pipeline recomputes
(granular_wsl.studies.claims) -> results/tables/claims.csv."""
from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.claims import ClaimsSettings, PaperValues, claims_table

log = script_logger(snakemake)
ph, inp = snakemake.params.physics, snakemake.input
chain = build_chain(ph["chain"], ph["angles_deg"], Material.from_config(ph["material"]),
                    float(ph["precompression_N"]), Boundary.from_config(ph["boundary"]), ph["eccentricity"])
sim, attrs = read_simulation(inp.sim)
paper = PaperValues(read_csv(inp.claims).set_index("claim")["paper_value"],
                    read_csv(inp.parameters).set_index("parameter")["value"], read_csv(inp.paper_wsl))
table = claims_table(chain, paper, sim.f_wall, attrs, read_csv(inp.amplitude).set_index("wsl"), read_csv(inp.calibration),
                     ClaimsSettings.from_config(snakemake.params.claims, snakemake.params.damping_tau_s, ph["wsl"]))
write_csv(snakemake.output.table, table)
log.info("\n%s", table[["claim", "paper_value", "recomputed_value", "verdict"]].to_string())
