"""The tables of a Fig. 5 design's chain and fit, as rules design_chain and design_fit write them
(``results/chains/<design>.csv``, ``results/tables/design_fit_<design>.csv``)."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..physics.chain import Chain, chain_table
from ..physics.contact import Eccentricity
from ..physics.params import Material
from ..studies.design import DesignSpec, design_angles
from ..studies.design_fit import design_fit_row, design_source


def fit_table(name: str, design: Mapping[str, Any], search: pd.DataFrame, claims: pd.DataFrame,
              fitted_keys: Sequence[str], search_design: str, parent_fit: pd.DataFrame | None,
              claims_file: str = "data_ref/fig5_claims.csv") -> pd.DataFrame:
    """The fit of design ``name`` to its ``paper_claim`` row of ``claims`` (indexed by design): the
    least-mismatch feasible row of its search table (``studies.design_fit.design_fit_row``)."""
    if design.get("paper_claim") not in claims.index:
        raise ValueError(f"designs.{name}.paper_claim: got {design.get('paper_claim')!r}, not a row of "
                         f"{claims_file} (rows: {sorted(claims.index)}). Fix: name one of them.")
    return pd.DataFrame([design_fit_row(name, design, search, claims.loc[design["paper_claim"]], tuple(fitted_keys),
                                        search_design, parent_fit)])


def design_table(chain: Chain, spec: DesignSpec, settings: Mapping[str, Any], material: Material,
                 eccentricity: Eccentricity) -> dict[str, Any]:
    """Columns of ``results/chains/<design>.csv``: those of rule chain (``physics.chain.chain_table``),
    then the design's own: which contacts are graded, their angles before rounding to the design's
    resolution (``studies.design.design_angles``), their target f_b (Eq. 6), the resolution, the
    claim row of data_ref/fig5_claims.csv it was fitted to ('' if none) and where its parameters
    came from."""
    graded = np.zeros(chain.n_particles - 1, dtype=int)
    graded[spec.graded_index] = 1
    target = np.full(chain.n_particles - 1, np.nan)
    target[spec.graded_index] = spec.target_f_b_hz()
    return {
        **chain_table(chain, eccentricity),
        "graded": graded,
        "angle_exact_deg": design_angles(spec, material, chain.precompression_N, eccentricity, rounded=False),
        "target_f_b_hz": target,
        "angle_resolution_deg": np.nan if spec.angle_resolution_deg is None else spec.angle_resolution_deg,
        "fitted_to": settings.get("fit", {}).get("fitted_to", ""),
        "design_source": design_source(settings),
    }
