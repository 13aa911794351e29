# Getters and checks of the robust-design stage (studies_robust.smk), kept apart from the rules.
ROBUST = (config.get("sensitivity") or {}).get("robust_design") or {}
ROBUST_FAMILIES = list(ROBUST.get("families") or [])


def _robust_check():
    """Semantic checks of sensitivity.robust_design, before any job runs."""
    problems = []
    for fam in ROBUST_FAMILIES:
        if fam not in DESIGNS_SEARCHED:
            problems.append(f"sensitivity.robust_design.families: {fam!r} is not a design with a search block. "
                            f"Fix: use one of {DESIGNS_SEARCHED}.")
        elif not config["designs"][fam].get("paper_claim"):
            problems.append(f"sensitivity.robust_design.families: design {fam!r} has no paper_claim (the claim "
                            f"the robust design must meet). Fix: add designs.{fam}.paper_claim or drop it.")
    if ROBUST_FAMILIES and int(ROBUST["seed"]) == int(ROBUST["screen_seed"]):
        problems.append(f"sensitivity.robust_design: seed and screen_seed are both {ROBUST['seed']!r}; the gain "
                        "would be measured on the draws that chose the design. Fix: give them different values.")
    if problems:
        sys.exit("granular-wsl: config error(s):\n  - " + "\n  - ".join(problems))


_robust_check()


def robust_searches(wildcards):
    """The design search tables of the robust-design families, in family order."""
    return [f"results/tables/design_search_{f}.csv" for f in ROBUST_FAMILIES]


def robust_fits(wildcards):
    """The design_fit tables of the robust-design families (the current fits), in family order."""
    return [f"results/tables/design_fit_{f}.csv" for f in ROBUST_FAMILIES]


def robust_designs(wildcards):
    """Resolved settings (based_on merged) of each robust-design family."""
    return {f: job_settings(resolve_design(config["designs"], f)) for f in ROBUST_FAMILIES}
