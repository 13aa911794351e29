# granular-wsl: Wannier-Stark ladders and Bloch oscillations in 1D granular crystals.
# Thin entry point: configuration, validation, stage files, default target.
from snakemake.utils import min_version

min_version("9.0")

# A malformed config.yaml: name the line and column (Snakemake's own message names neither).
import sys
from granular_wsl.config import ConfigError, check_yaml_file

try:
    check_yaml_file("config.yaml")
except ConfigError as err:
    sys.exit(f"granular-wsl: {err}")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/contact.smk"
include: "workflow/rules/chains.smk"
include: "workflow/rules/linear.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/spectra.smk"
include: "workflow/rules/experiment.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/design.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/numerics.smk"
include: "workflow/rules/sensitivity.smk"


rule all:
    default_target: True
    input:
        ALL_TARGETS,
        scene_targets(),
