# Stage: the paper's figures (granular_wsl.plotting), PNG + PDF, captions in workflow/report/.


rule fig1e:
    input:
        contact_law="results/tables/contact_law.csv",
        chain=lambda w: f"results/chains/{fig_cfg()['chain']}.csv",
    output:
        png=report("results/figures/fig1e.png", caption="../report/fig1e.rst", category="Figures"),
        pdf="results/figures/fig1e.pdf",
    params:
        code=CODE,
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
        code=CODE,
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
        code=CODE,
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
        code=CODE,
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


ALL_TARGETS.extend(f"results/figures/{f}.{ext}" for f in _figures_available() for ext in ("png", "pdf"))
