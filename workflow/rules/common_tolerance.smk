# Getters and checks of the sensitivity stage (sensitivity.smk), kept apart from the rules.
SENS = config.get("sensitivity") or {}
SENS_CHAINS = sorted(SENS.get("chains") or {})
SENS_BUDGETS = sorted(SENS.get("budgets") or {})


def _sensitivity_check():
    """Semantic checks of the sensitivity section, before any job runs."""
    problems = []
    for ch in SENS_CHAINS:
        if ch not in CHAINS + DESIGNS:
            problems.append(f"sensitivity.chains.{ch}: not a configured chain or design. Fix: use one of "
                            f"{sorted(CHAINS + DESIGNS)}.")
        bo = (SENS["chains"][ch] or {}).get("bo_scene")
        if bo is not None and (bo not in SCENES or scene(bo)["chain"] != ch
                               or scene(bo)["excitation"]["kind"] != "gmsp"):
            problems.append(f"sensitivity.chains.{ch}.bo_scene: got {bo!r}; must be a GMSP scene on chain "
                            f"{ch!r}. Fix: pick one of {[s for s in SCENES if scene(s)['chain'] == ch]} or null.")
    for sc in SENS_BUDGETS:
        if sc not in SCENES or scene(sc)["excitation"]["kind"] != "gmsp":
            problems.append(f"sensitivity.budgets.{sc}: not a GMSP scene (the pulse defines the BO pair). "
                            f"Fix: use one of {[s for s in SCENES if scene(s)['excitation']['kind'] == 'gmsp']}.")
    if problems:
        sys.exit("granular-wsl: config error(s):\n  - " + "\n  - ".join(problems))


_sensitivity_check()


def sensitivity_bo_scene(wildcards):
    """The resolved GMSP scene that picks the chain's BO pair, or None."""
    bo = ((SENS.get("chains") or {}).get(wildcards.chain) or {}).get("bo_scene")
    return None if bo is None else scene(bo)


def budget_settings(wildcards):
    """The scene's targets and Monte Carlo quantities with the shared Monte Carlo/budget settings."""
    return {**SENS["budgets"][wildcards.scene], "monte_carlo": SENS["monte_carlo"], "budget": SENS["budget"]}
