"""Analysis of simulated or measured responses: power spectra along the chain, WSL peak picking
and the WSL table, space-time maps, Bloch-oscillation measures, and the error measures of the
verification studies. Imports ``physics`` and ``integrate``."""
from .spectra import PSD, psd_along_chain
from .wsl import WSLCriteria, WSLPeak, pick_wsl_from_modes, pick_wsl_from_psd

__all__ = ["PSD", "WSLCriteria", "WSLPeak", "pick_wsl_from_modes", "pick_wsl_from_psd", "psd_along_chain"]
