"""The quantities of many mis-set chains at once (``studies.tolerance``'s Monte Carlo): each
chain rebuilt through Eq. (2) from its nominal angles plus errors, its eigenmodes (Eq. 5) in one
LAPACK call, the WSLs tracked by shape and the Bloch-oscillation pair re-picked from a tabulated
drive spectrum."""
from __future__ import annotations

import functools
from typing import Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import NDArray

from ..analysis.bloch import bo_from_modes, bo_pairs, drive_spectrum
from ..analysis.wsl import WSLCriteria
from ..analysis.wsl_tracking import track_wsl, wsl_reference
from ..physics.chain import ChainFactory
from ..physics.contact import hertz_beta_array, linear_stiffness
from ..physics.excitation import Excitation
from ..physics.linear import ChainStack, eigenmodes, stacked_eigenmodes
from .angle_errors import misset_angles

__all__ = ["sample_quantities"]


class _DriveSpectrum:
    """|U0(f)| of ``bloch.drive_spectrum`` tabulated once on a grid of ``step_hz`` and
    interpolated (cubic): the spectrum of a pulse of length T varies on the scale 1/T (300 Hz
    for the paper's GMSP), so a 20 Hz grid leaves a relative error ~(20/300)^4 ~ 2e-5, far
    below what changes the dominant pair except at a near tie (tests compare the picks)."""

    def __init__(self, exc: Excitation, f_max_hz: float, step_hz: float = 20.0) -> None:
        f = np.arange(0.0, f_max_hz + 2 * step_hz, step_hz)
        self._spline = scipy.interpolate.CubicSpline(f, drive_spectrum(exc, f))
        self.f_max_hz = float(f[-1])

    def __call__(self, f_hz: NDArray[np.float64]) -> NDArray[np.float64]:
        if np.max(f_hz) > self.f_max_hz:
            raise ValueError(f"mode at {np.max(f_hz):.6g} Hz beyond the tabulated drive spectrum "
                             f"({self.f_max_hz:.6g} Hz)")
        return np.abs(self._spline(f_hz))


@functools.lru_cache(maxsize=8)
def _drive_table(exc: Excitation, f_max_hz: float) -> _DriveSpectrum:
    """``_DriveSpectrum`` of ``exc`` up to ``f_max_hz``, tabulated once per process: every Monte
    Carlo of a study shares its nominal chain, hence its table."""
    return _DriveSpectrum(exc, f_max_hz)


def sample_quantities(angles_deg: Sequence[float], factory: ChainFactory, errors_deg: NDArray[np.float64],
                      quantities: Sequence[str], criteria: WSLCriteria = WSLCriteria(),
                      bo_excitation: Excitation | None = None) -> pd.DataFrame:
    """Quantities of the mis-set chains (one row per sample, ``errors_deg`` (samples, N-1) the
    angle errors in deg): each chain rebuilt through Eq. (2) by ``factory`` (material, F0,
    boundary, eccentricity) and its eigenmodes (Eq. 5), the WSLs tracked by shape (``analysis.wsl_tracking.track_wsl``), the BO
    period re-picked by ``bloch.bo_from_modes`` as the pipeline would.

    All chains at once: Eq. (2) over the array of angles (``contact.hertz_beta_array``) and the
    eigenmodes in one LAPACK call (``linear.stacked_eigenmodes``), both with the bits of the
    chain-by-chain ``build_chain`` and ``eigenmodes``; the pair by ``bloch.bo_pairs``.

    Columns: sample, each quantity, ``<WSLn>_mac`` per tracked WSL and ``bo_pair_changed``
    (1 where the dominant pair is not the nominal chain's modes).
    """
    material, precompression_N, boundary = factory.material, factory.precompression_N, factory.boundary
    base = np.asarray(angles_deg, float)
    nominal = factory.chain(base, "nominal")
    labels = sorted({q.split("_")[0] for q in quantities if q.startswith("WSL")})
    ref = wsl_reference(nominal, criteria) if labels else None
    unknown = [w for w in labels if ref is not None and w not in ref.labels]
    if unknown:
        raise ValueError(f"quantities {unknown}: chain has WSLs {list(ref.labels)} only")  # type: ignore[union-attr]
    want_bo = any(q.startswith("bo_") for q in quantities)
    if want_bo and bo_excitation is None:
        raise ValueError("BO quantities need the excitation that defines the dominant pair (bo_excitation)")
    angles = misset_angles(base, errors_deg)
    beta = hertz_beta_array(angles, material, factory.eccentricity)
    stack = ChainStack(linear_stiffness(beta, precompression_N), material.mass, boundary.k_actuator, boundary.k_wall)
    modes = stacked_eigenmodes(stack)
    n = np.arange(1, base.size + 2)
    rows = np.arange(stack.n_chains)
    out: dict[str, NDArray[np.float64]] = {"sample": rows}
    if ref is not None:
        tracked = [track_wsl(modes[s], ref) for s in range(stack.n_chains)]
        for w in labels:
            col = ref.index(w)
            idx = np.array([t[0][col] for t in tracked])
            out[f"{w}_freq_hz"] = modes.freq_hz[rows, idx]
            out[f"{w}_centre_particle"] = (n * modes.shapes[rows, :, idx] ** 2).sum(axis=1)
            out[f"{w}_mac"] = np.array([t[1][col] for t in tracked])
    if want_bo:
        modes0 = eigenmodes(nominal)
        b0 = bo_from_modes(nominal, bo_excitation, modes0)  # type: ignore[arg-type]
        spectrum = _drive_table(bo_excitation, 1.5 * float(modes0.freq_hz.max()))  # type: ignore[arg-type]
        lo, hi = bo_pairs(stack, modes, spectrum(modes.freq_hz))
        out["bo_period_s"] = 1.0 / (modes.freq_hz[rows, hi] - modes.freq_hz[rows, lo])
        for tag, i in (("low", lo), ("high", hi)):
            out[f"bo_{tag}_freq_hz"] = modes.freq_hz[rows, i]
            out[f"bo_{tag}_centre_particle"] = (n * modes.shapes[rows, :, i] ** 2).sum(axis=1)
        out["bo_pair_changed"] = ((lo != b0.mode_low) | (hi != b0.mode_high)).astype(float)
    table = pd.DataFrame(out)
    missing = [q for q in quantities if q not in table.columns]
    if missing:
        raise ValueError(f"unknown quantities {missing}; the Monte Carlo gives WSL<n>_freq_hz, "
                         "WSL<n>_centre_particle, bo_period_s, bo_low/high_freq_hz, bo_low/high_centre_particle")
    return table
