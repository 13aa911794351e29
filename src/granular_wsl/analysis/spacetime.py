"""Space-time maps of |velocity| (paper Figs. 4, 5c-d) and where the energy sits."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def spacetime_map(t: NDArray[np.float64], v: NDArray[np.float64], factor: int = 10
                  ) -> dict[str, NDArray[np.float64]]:
    """|v| on a grid ``factor`` times coarser (max of |v| over each block, so no peak is lost),
    and each particle's share of the time-integrated kinetic energy."""
    if factor < 1:
        raise ValueError(f"decimate factor must be >= 1, got {factor!r}")
    n_t = (t.size // factor) * factor
    av = np.abs(v[:n_t]).reshape(-1, factor, v.shape[1]).max(axis=1)
    ke = (v**2).sum(axis=0)
    return {"t": t[:n_t:factor], "abs_v": av, "energy_share": ke / ke.sum(),
            "particle": np.arange(1, v.shape[1] + 1, dtype=float)}
