# Getters and checks of the robust-design stage (studies_robust.smk), kept apart from the rules.
ROBUST = (config.get("sensitivity") or {}).get("robust_design") or {}
ROBUST_FAMILIES = list(ROBUST.get("families") or [])


def robust_searches(wildcards):
    """The design search tables of the robust-design families, in family order."""
    return [f"results/tables/design_search_{f}.csv" for f in ROBUST_FAMILIES]


def robust_fits(wildcards):
    """The design_fit tables of the robust-design families (the current fits), in family order."""
    return [f"results/tables/design_fit_{f}.csv" for f in ROBUST_FAMILIES]


def robust_designs(wildcards):
    """Resolved settings (based_on merged) of each robust-design family."""
    return {f: job_settings(resolve_design(config["designs"], f)) for f in ROBUST_FAMILIES}
