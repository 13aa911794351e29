# Getters of the verification stage (kept apart from its rules: `snakemake --lint` wants rules and
# functions in different files).


def numerics_cfg(section):
    """The validated numerics.<section> settings (defaults filled by the schema)."""
    return dict(config["numerics"][section])


def numerics_wp_params(wildcards):
    return numerics_cfg("work_precision")


def numerics_stability_params(wildcards):
    return numerics_cfg("stability")


def verification_scene(section):
    """The resolved scene whose problem numerics.<section> runs on (numerics.<section>.scene, or its default: pipeline.config.verification_scene_name),
    with numerics.work_precision.chain replacing its chain (and that chain's settings) where given."""
    cfg = config["numerics"][section]
    name = verification_scene_name(config, section)
    if cfg.get("chain") is None:
        return job_scene(name)
    moved = {**config, "scenes": {**config["scenes"], name: {**config["scenes"][name], "chain": cfg["chain"]}}}
    return {k: v for k, v in resolve_scene(moved, name).items() if k not in ("products", "paper_ref")}


def verification_chain_csv(section):
    return f"results/chains/{verification_scene(section)['chain']}.csv"
