# Stage: the paper's figures (granular_wsl.plotting), PNG + PDF, captions in workflow/report/.


rule fig1e:
    input:
        contact_law="results/tables/contact_law.csv",
        chain=lambda w: f"results/chains/{fig_cfg()['chain']}.csv",
    output:
        png=report("results/figures/fig1e.png", caption="../report/fig1e.rst", category="Figures"),
        pdf="results/figures/fig1e.pdf",
    log:
        "logs/figures/fig1e.log",
    benchmark:
        "results/benchmarks/rules/fig1e.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["fig1"],
        figures=fig_params,
    script:
        "../scripts/fig1.py"


rule fig2:
    input:
        dimer=lambda w: f"results/chains/{fig_cfg()['dimer_chain']}.csv",
        band_edges=lambda w: f"results/tables/band_edges_{fig_cfg()['chain']}.csv",
    output:
        png=report("results/figures/fig2.png", caption="../report/fig2.rst", category="Figures"),
        pdf="results/figures/fig2.pdf",
    log:
        "logs/figures/fig2.log",
    benchmark:
        "results/benchmarks/rules/fig2.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["fig2"],
        figures=fig_params,
        material=lambda w: chain_of(fig_cfg()["dimer_chain"])["material"],
    script:
        "../scripts/fig2.py"


rule fig3:
    input:
        unpack(fig3_inputs),
    output:
        png=report("results/figures/fig3.png", caption="../report/fig3.rst", category="Figures"),
        pdf="results/figures/fig3.pdf",
    log:
        "logs/figures/fig3.log",
    benchmark:
        "results/benchmarks/rules/fig3.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["fig3"],
        figures=fig3_params,
    script:
        "../scripts/fig3.py"


rule fig4:
    input:
        unpack(fig4_inputs),
    output:
        png=report("results/figures/fig4.png", caption="../report/fig4.rst", category="Figures"),
        pdf="results/figures/fig4.pdf",
    log:
        "logs/figures/fig4.log",
    benchmark:
        "results/benchmarks/rules/fig4.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["fig4"],
        figures=fig_params,
        psd_scene=lambda w: fig_cfg()["psd_scene"],
    script:
        "../scripts/fig4.py"


ALL_TARGETS.extend(f"results/figures/{f}.{ext}" for f in _figures_available() for ext in ("png", "pdf"))


rule fig5:
    input:
        psd=lambda w: [f"results/psd/{s}.h5" for s in fig5_scenes("chirp")],
        band_edges=lambda w: [f"results/tables/band_edges_{scene(s)['chain']}.csv" for s in fig5_scenes("chirp")],
        chains=lambda w: [f"results/chains/{scene(s)['chain']}.csv" for s in fig5_scenes("chirp")],
        sims=lambda w: [f"results/sims/{s}.h5" for s in fig5_scenes("gmsp")],
        bloch=lambda w: [f"results/bloch/{s}.csv" for s in fig5_scenes("gmsp")],
    output:
        png=report("results/figures/fig5.png", caption="../report/fig5.rst", category="Figures"),
        pdf="results/figures/fig5.pdf",
        png_raw="results/figures/fig5_raw.png",
        pdf_raw="results/figures/fig5_raw.pdf",
    log:
        "logs/fig5.log",
    benchmark:
        "results/benchmarks/rules/fig5.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["fig5"],
        psd_scenes=lambda w: fig5_scenes("chirp"),
        pulse_scenes=lambda w: fig5_scenes("gmsp"),
        f_range_hz=config["figures"]["f_range_hz"],
        psd_decades=config["figures"]["psd_decades"],
        t_max_s=config["figures"]["t_max_s"],
        provenance=fig5_provenance,
    script:
        "../scripts/fig5.py"


# A fig5 scene's own output is its panel's data: a chirp scene's PSD map, a pulse scene's BO row.
PRODUCTS["fig5"] = lambda s: [
    f"results/psd/{s}.h5" if scene(s)["excitation"]["kind"] == "chirp" else f"results/bloch/{s}.csv"
]
GATHERED["fig5"] = lambda: [f"results/figures/{f}.{e}" for f in ("fig5", "fig5_raw") for e in ("png", "pdf")]
