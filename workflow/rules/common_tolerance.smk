# Getters and checks of the sensitivity stage (studies_tolerance.smk), kept apart from the rules.
SENS = config.get("sensitivity") or {}
SENS_CHAINS = sorted(SENS.get("chains") or {})
SENS_BUDGETS = sorted(SENS.get("budgets") or {})


def sensitivity_bo_scene(wildcards):
    """The resolved GMSP scene that picks the chain's BO pair, or None."""
    bo = ((SENS.get("chains") or {}).get(wildcards.chain) or {}).get("bo_scene")
    return None if bo is None else scene(bo)


def budget_settings(wildcards):
    """The scene's targets and Monte Carlo quantities with the shared Monte Carlo/budget settings."""
    return {**SENS["budgets"][wildcards.scene], "monte_carlo": SENS["monte_carlo"], "budget": SENS["budget"]}
