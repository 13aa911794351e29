"""Rule fig5: tailored Bloch oscillations. (a)-(b) PSD maps of the linear and quadratic designs
under the chirp, with the analytic band edges (Eq. 6, dashed) and the designed angles above;
(c)-(d) |v| space-time maps under the GMSP at f_c, localisation range (90 % energy) dashed."""
from pathlib import Path

import matplotlib.ticker
import numpy as np
from matplotlib.colors import Normalize

from granular_wsl import plotting
from granular_wsl.io import read_csv, read_psd, read_simulation
from granular_wsl.logs import script_logger
from granular_wsl.provenance import provenance

log = script_logger(snakemake)
p = snakemake.params
inp = snakemake.input
bloch = read_csv(inp.bloch).set_index("scene")
ncol = len(p.psd_scenes)
if ncol == 0 or len(p.pulse_scenes) != ncol:
    raise ValueError(f"fig5 needs as many chirp as pulse scenes with product 'fig5', got "
                     f"{p.psd_scenes} and {p.pulse_scenes}. Fix: list 'fig5' in one of each per design.")
fig = plotting.plt.figure(figsize=(plotting.DOUBLE_COLUMN_IN, 0.95 * plotting.DOUBLE_COLUMN_IN),
                          layout="constrained")
grid = fig.add_gridspec(3, ncol, height_ratios=[0.32, 1.0, 0.8])
psds = [read_psd(f)[0] for f in inp.psd]
norm = plotting.log_norm(*(q.psd for q in psds), decades=float(p.psd_decades))
for c in range(ncol):
    chain = read_csv(inp.chains[c])
    edges = read_csv(inp.band_edges[c])
    cells = edges[edges["is_unit_cell"] == 1]
    top = fig.add_subplot(grid[0, c])
    chain_name = Path(inp.chains[c]).stem
    graded = chain["graded"] == 1 if "graded" in chain else chain["angle_deg"] < 90
    x = chain["contact"][graded] + 0.5  # contact j sits between particles j and j+1
    top.plot(x, chain["angle_deg"][graded], "o-", color=plotting.COLORS["marker"], ms=3)
    top.set_xlim(0.5, len(chain) + 1.5)
    top.set_ylabel("angle (deg)")
    top.set_xticklabels([])
    top.set_title(f"{chain_name}: graded angles (soft {chain['angle_deg'][~graded].iloc[0]:g} deg)",
                  loc="right", pad=2, fontsize=7)
    plotting.panel_label(top, "ab"[c])
    ax = fig.add_subplot(grid[1, c])
    mesh = plotting.psd_map(ax, psds[c].freq_hz, psds[c].psd, norm, tuple(p.f_range_hz),
                            {k: cells[k].to_numpy() for k in ("center_particle", "f_a_hz", "f_b_hz", "f_c_hz")})
    sc = p.pulse_scenes[c]
    fc = float(bloch.loc[sc, "f_c_hz"])
    ax.axhline(fc / 1e3, color="0.3", ls=":", lw=0.8)
    ax.text(len(chain) + 1.3, fc / 1e3, r"$f_c$", va="bottom", ha="right", fontsize=7, color="0.3")
    if c == ncol - 1:
        plotting.colorbar(fig, mesh, ax, r"PSD of $v$ ((m/s)$^2$/Hz)")
    sim, _ = read_simulation(inp.sims[c])
    ax2 = fig.add_subplot(grid[2, c])
    region = (int(bloch.loc[sc, "loc_first_particle"]), int(bloch.loc[sc, "loc_last_particle"]))
    after = sim.t >= float(bloch.loc[sc, "analysis_start_s"])  # the pulse itself would swamp the BO
    vnorm = Normalize(0.0, float(np.abs(sim.v[after]).max()))
    m2 = plotting.spacetime(ax2, sim.t, sim.v, vnorm, region, p.t_max_s)
    ax2.set_title(f"{fc / 1e3:g} kHz: particles {region[0]}-{region[1]}, "
                  f"$T_B$ = {bloch.loc[sc, 'bo_period_s'] * 1e3:.2f} ms", loc="right", pad=2, fontsize=7)
    cb = plotting.colorbar(fig, m2, ax2, r"$|v|$ ($\mu$m/s, clipped)")
    cb.formatter = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v * 1e6:g}")
    cb.update_ticks()
    plotting.panel_label(ax2, "cd"[c])
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(p.provenance),
              "Fig. 5: tailored Bloch oscillations")
log.info("fig5: %s / %s", p.psd_scenes, p.pulse_scenes)
