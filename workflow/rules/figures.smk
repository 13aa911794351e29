# Stage: the paper's figures (granular_wsl.plotting), PNG + PDF, captions in workflow/report/.


def fig_cfg():
    return config["figures"]


def fig3_inputs(wildcards):
    s = fig_cfg()["psd_scene"]
    return {"psd_sim": f"results/psd/{s}.h5", "psd_exp": f"results/experiment/psd/{s}.h5",
            "wsl_sim": "results/tables/wsl_peaks.csv", "wsl_exp": f"results/experiment/wsl_{s}.csv",
            "chain": f"results/chains/{scene(s)['chain']}.csv"}


def fig4_inputs(wildcards):
    rows = fig_cfg()["spacetime"]
    return {"sim": [f"results/spacetime/{r['scene']}.h5" for r in rows],
            "exp": [f"results/experiment/spacetime/{r['scene']}.h5" for r in rows],
            "wsl": "results/tables/wsl_peaks.csv"}


def fig_params(wildcards):
    return dict(fig_cfg())


def fig3_params(wildcards):
    return {**fig_cfg(), "scene": _experiment_scene(fig_cfg()["psd_scene"]),
            "match_rel_distance": config["experiment"]["match_rel_distance"]}


rule fig1e:
    input:
        contact_law="results/tables/contact_law.csv",
        chain=lambda w: f"results/chains/{fig_cfg()['chain']}.csv",
    output:
        png=report("results/figures/fig1e.png", caption="../report/fig1e.rst", category="Figures"),
        pdf="results/figures/fig1e.pdf",
    params:
        figures=fig_params,
    log:
        "logs/figures/fig1e.log",
    benchmark:
        "results/benchmarks/rules/fig1e.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/fig1.py"


rule fig2:
    input:
        dimer=lambda w: f"results/chains/{fig_cfg()['dimer_chain']}.csv",
        band_edges=lambda w: f"results/tables/band_edges_{fig_cfg()['chain']}.csv",
    output:
        png=report("results/figures/fig2.png", caption="../report/fig2.rst", category="Figures"),
        pdf="results/figures/fig2.pdf",
    params:
        figures=fig_params,
        material=config["material"],
    log:
        "logs/figures/fig2.log",
    benchmark:
        "results/benchmarks/rules/fig2.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/fig2.py"


rule fig3:
    input:
        unpack(fig3_inputs),
    output:
        png=report("results/figures/fig3.png", caption="../report/fig3.rst", category="Figures"),
        pdf="results/figures/fig3.pdf",
    params:
        figures=fig3_params,
    log:
        "logs/figures/fig3.log",
    benchmark:
        "results/benchmarks/rules/fig3.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/fig3.py"


rule fig4:
    input:
        unpack(fig4_inputs),
    output:
        png=report("results/figures/fig4.png", caption="../report/fig4.rst", category="Figures"),
        pdf="results/figures/fig4.pdf",
    params:
        figures=fig_params,
        psd_scene=lambda w: fig_cfg()["psd_scene"],
    log:
        "logs/figures/fig4.log",
    benchmark:
        "results/benchmarks/rules/fig4.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/fig4.py"


def _figures_available():
    """The figures whose chains and scenes this config has (a small user config may have none)."""
    f = fig_cfg()
    out = []
    if f["chain"] in CHAINS:
        out.append("fig1e")
        if f["dimer_chain"] in CHAINS:
            out.append("fig2")
    if f["psd_scene"] in scenes_with("experiment") and f["psd_scene"] in scenes_with("wsl_peaks"):
        out.append("fig3")
        rows = f["spacetime"]
        if rows and all(r["scene"] in scenes_with("experiment") and r["scene"] in scenes_with("spacetime")
                        for r in rows):
            out.append("fig4")
    return out


ALL_TARGETS.extend(f"results/figures/{f}.{ext}" for f in _figures_available() for ext in ("png", "pdf"))
