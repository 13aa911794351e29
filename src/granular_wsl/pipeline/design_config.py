"""The designs section of the config resolved: a design's settings with its ``based_on``
parents merged in, where its searched keys come from (the fit of which design, the search of
which), and the section's checks (a fitted key given by hand, a select without a search, seeds).
The study side of a fit (selecting the row, applying it to the resolved settings) is
``studies.design_fit``, which receives resolved settings only."""
from __future__ import annotations

from typing import Any, Mapping

from ..studies.design_fit import searched_keys

#: keys of a design a parent does not pass on to a design based_on it
NOT_INHERITED = ("description", "search", "select", "based_on")


def resolve_design(designs: Mapping[str, Mapping[str, Any]], name: str) -> dict[str, Any]:
    """The config settings of design ``name`` with ``based_on`` parents merged in (child keys
    win; description, search, select and based_on are not inherited). A design that is fitted
    (:func:`fit_source`) lacks its searched keys here: they come from the fit."""
    if name not in designs:
        raise ValueError(f"unknown design {name!r}; known designs: {sorted(designs)}")
    out: dict[str, Any] = {}
    for i, cur in enumerate(lineage(designs, name)):
        for k, v in designs[cur].items():
            if k not in out and (i == 0 or k not in NOT_INHERITED):
                out[k] = v
    out.pop("based_on", None)
    need = ("profile",) if fit_source(designs, name) else ("profile", "f_b_start_hz", "f_b_end_hz")
    if any(k not in out for k in need):
        raise ValueError(f"designs.{name}: needs {', '.join(need)} (own or via based_on). Fix: add them"
                         + ("." if len(need) == 1 else ", or a search: block to fit them to the paper's claims."))
    return out


def lineage(designs: Mapping[str, Mapping[str, Any]], name: str) -> list[str]:
    """``name``, its parent, grandparent, ... along ``based_on``."""
    seen: list[str] = []
    cur: str | None = name
    while cur is not None:
        if cur in seen:
            raise ValueError(f"designs.{name}.based_on: cycle {' -> '.join(seen + [cur])}. Fix: break it.")
        if cur not in designs:
            raise ValueError(f"designs.{seen[-1]}.based_on: unknown design {cur!r}; known: {sorted(designs)}")
        seen.append(cur)
        cur = designs[cur].get("based_on")
    return seen


def fit_source(designs: Mapping[str, Mapping[str, Any]], name: str) -> str | None:
    """The design whose fit file (results/tables/design_fit_<it>.csv) gives ``name``'s searched
    keys: the first of ``name`` and its ancestors with a search or select block; None if none."""
    return next((d for d in lineage(designs, name) if "search" in designs[d] or "select" in designs[d]), None)


def search_source(designs: Mapping[str, Mapping[str, Any]], name: str) -> str:
    """The design whose search table a fitted design ``name`` selects from: itself if it has a
    search block, else (a ``select:`` design) its nearest ancestor with one."""
    for d in lineage(designs, name):
        if "search" in designs[d]:
            return d
    raise ValueError(f"designs.{name}.select: a selection needs a search to select from, and neither "
                     f"{name!r} nor its based_on ancestors have a search: block. Fix: add based_on: <a design "
                     "with a search> or a search: block.")


def fitted_keys(designs: Mapping[str, Mapping[str, Any]], name: str) -> tuple[str, ...]:
    """The keys of design ``name`` that come from its fit (empty for a design given by hand)."""
    if fit_source(designs, name) is None:
        return ()
    root = search_source(designs, fit_source(designs, name))
    return searched_keys(designs[root]["search"], resolve_design(designs, name)["profile"])


def design_problems(designs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Designs the config cannot give: broken based_on, missing keys, a fitted key also given
    by hand (in the design or a design based_on it), a search without paper_claim."""
    problems: list[str] = []
    for name, own in designs.items():
        try:
            settings = resolve_design(designs, name)
            keys = fitted_keys(designs, name)
        except ValueError as err:
            problems.append(str(err))
            continue
        src = fit_source(designs, name)
        for k in keys:
            if k in own:
                via = ("its search: block fits it" if "search" in own else
                       f"it takes {k} from the fit of designs.{src}" if src != name else
                       f"it selects {k} from designs.{search_source(designs, name)}.search")
                problems.append(f"designs.{name}.{k}: given ({own[k]!r}), but {via} "
                                f"(results/tables/design_fit_{src}.csv); a key has one source. Fix: remove "
                                f"designs.{name}.{k}, or drop the search/select/based_on to give the design by hand.")
        hold = list((own.get("select") or {}).get("hold") or [])
        parent = own.get("based_on")
        if hold and (parent is None or fit_source(designs, parent) is None):
            problems.append(f"designs.{name}.select.hold: {hold} are held at the fit of the design this one is "
                            f"based_on, but {'it has no based_on' if parent is None else repr(parent) + ' is not fitted'}. "
                            "Fix: base it on a design with a search: block, or drop hold.")
        elif hold and set(hold) - set(keys):
            problems.append(f"designs.{name}.select.hold: {sorted(set(hold) - set(keys))} are not searched keys "
                            f"(searched: {list(keys)}). Fix: hold only searched keys.")
        if "search" in own or "select" in own:
            if not settings.get("paper_claim"):
                problems.append(f"designs.{name}: a fit needs paper_claim, the row of data_ref/fig5_claims.csv "
                                "whose localisation range and BO period it matches. Fix: add paper_claim: linear "
                                "(or another row of that file), or drop the search: block and give the values.")
    return problems
