"""granular-wsl: Wannier-Stark ladders and Bloch oscillations in 1D granular crystals.

Replicates and extends Shi, Chaunsali, Wu, Yang, "Elastic Wannier-Stark Ladders and Bloch
Oscillations in 1D Granular Crystals", J. Appl. Phys. (2018). Modules are named after what
they compute: ``contact`` (Eq. 1-2), ``chain`` (static state, Eq. 6 band edges), ``linear``
(Eq. 5), ``excitation`` (chirp, GMSP), ``dynamics`` (Eq. 4, 6a/6b), ``spectra`` (PSD), ``wsl``
(ladder peak picking). All quantities are SI.
"""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("granular-wsl")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0+unknown"
