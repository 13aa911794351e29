# granular-wsl: Wannier-Stark ladders and Bloch oscillations in 1D granular crystals.
# Thin entry point: configuration, validation, stage files, the default target and the per-scene one.
from snakemake.utils import min_version

min_version("9.0")

# A malformed config.yaml: name the line and column (Snakemake's own message names neither).
import sys
from granular_wsl.pipeline.config import check_report_inputs, check_yaml_file, exit_on_config_error

exit_on_config_error(check_yaml_file, "config.yaml")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/physics.smk"
include: "workflow/rules/integrate.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/studies_design.smk"
include: "workflow/rules/studies_robust.smk"
include: "workflow/rules/studies_experiment.smk"
include: "workflow/rules/studies_sweeps.smk"
include: "workflow/rules/studies_verification.smk"
include: "workflow/rules/studies_tolerance.smk"
include: "workflow/rules/plotting.smk"


rule all:
    default_target: True
    input:
        ALL_TARGETS,
        scene_targets(),


# One scene's products and nothing else: `snakemake --cores 2 results/scenes/<scene>.done`
# (the file lists them). Gathered tables and figures come with `all` or their own path.
rule scene:
    input:
        lambda w: scene_products(w.scene),
    output:
        "results/scenes/{scene}.done",
    log:
        "logs/scene/{scene}.log",
    localrule: True
    conda:
        "workflow/envs/granular-wsl.yaml"
    shell:
        "printf '%s\\n' {input} > {output} 2> {log}"


# `snakemake --report` after a partial run: one message naming every missing file.
exit_on_config_error(check_report_inputs, sys.argv[1:], ALL_TARGETS + scene_targets())
