"""Tracking the WSLs of a nominal chain through perturbed chains of the same length.

The nominal WSLs are the modes that ``wsl.pick_wsl_from_modes`` picks (the pipeline's own
criteria), each the eigenmode (Eq. 5) nearest the picked frequency. A WSL of a perturbed chain
is the mode whose shape best overlaps the nominal WSL's shape: the modal assurance criterion
MAC = (phi_ref . phi)^2 (unit shapes), matched one-to-one by
``scipy.optimize.linear_sum_assignment``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray

from ..physics.chain import Chain, local_band_edges
from ..physics.linear import Eigenmodes, eigenmodes
from .wsl import WSLCriteria, pick_wsl_from_modes

__all__ = ["WSLReference", "wsl_reference", "track_wsl"]


@dataclass(frozen=True)
class WSLReference:
    """The nominal chain's WSL modes, the targets that perturbed chains are tracked against."""

    labels: tuple[str, ...]
    mode_index: NDArray[np.int64]  # index into eigenmodes(chain).freq_hz
    freq_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]  # (N particles, W) unit columns
    peak_particles: tuple[tuple[int, ...], ...]  # 1-based

    @classmethod
    def from_modes(cls, chain: Chain, modes: Eigenmodes, criteria: WSLCriteria = WSLCriteria()) -> "WSLReference":
        """The WSLs among ``modes`` (the eigenmodes of ``chain``); no WSL at all for a chain
        without localised modes in its optical band (``labels`` empty)."""
        peaks = pick_wsl_from_modes(modes, local_band_edges(chain), criteria)
        idx = np.array([int(np.argmin(np.abs(modes.freq_hz - p.freq_hz))) for p in peaks], dtype=np.int64)
        return cls(labels=tuple(p.label for p in peaks), mode_index=idx, freq_hz=modes.freq_hz[idx],
                   shapes=modes.shapes[:, idx], peak_particles=tuple(p.peak_particles for p in peaks))

    def index(self, label: str) -> int:
        if label not in self.labels:
            raise ValueError(f"unknown WSL label {label!r}; this chain has {list(self.labels)}")
        return self.labels.index(label)


def wsl_reference(chain: Chain, criteria: WSLCriteria = WSLCriteria()) -> WSLReference:
    """WSLs of the nominal chain with their mode shapes; a chain without any WSL is refused."""
    ref = WSLReference.from_modes(chain, eigenmodes(chain), criteria)
    if not ref.labels:
        raise ValueError(f"chain {chain.name!r} has no WSL mode under the wsl criteria {criteria}")
    return ref


def track_wsl(modes: Eigenmodes, ref: WSLReference) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(mode index, MAC) of each reference WSL among ``modes``, one-to-one (Hungarian matching)."""
    if modes.shapes.shape[0] != ref.shapes.shape[0]:
        raise ValueError(f"track_wsl: modes of {modes.shapes.shape[0]} particles, reference of "
                         f"{ref.shapes.shape[0]}; compare chains of equal length")
    mac = (ref.shapes.T @ modes.shapes) ** 2  # (W, N)
    rows, cols = scipy.optimize.linear_sum_assignment(-mac)
    order = np.argsort(rows)
    cols = cols[order]
    return cols.astype(np.int64), mac[np.arange(len(cols)), cols]
