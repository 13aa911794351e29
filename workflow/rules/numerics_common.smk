# Getters of the numerics stage (kept apart from its rules: `snakemake --lint` wants rules and
# functions in different files).


def numerics_cfg(section):
    """The validated numerics.<section> settings (defaults filled by the schema)."""
    return dict(config["numerics"][section])


def numerics_wp_params(wildcards):
    return numerics_cfg("work_precision")


def numerics_stability_params(wildcards):
    return numerics_cfg("stability")


def numerics_wp_angles(wildcards):
    """Contact angles of the chain the work-precision report runs on (numerics.work_precision.chain)."""
    name = config["numerics"]["work_precision"].get("chain")
    if name is None:
        name = "paper" if "paper" in config["chains"] else next(iter(config["chains"]))
    return config["chains"][name]["angles_deg"]
