"""granular-wsl: Wannier-Stark ladders and Bloch oscillations in 1D granular crystals.

Replicates and extends Shi, Chaunsali, Wu, Yang, "Elastic Wannier-Stark Ladders and Bloch
Oscillations in 1D Granular Crystals", J. Appl. Phys. (2018). Layers, each a subpackage, with
imports going downward only (docs/ARCHITECTURE.md):

* ``physics``: parameters, contact law (Eq. 1-2), chain and band edges (Eq. 6), linear modes
  (Eq. 5), excitations, equations of motion (Eq. 4, 6a/6b), energy;
* ``integrate``: one front door ``simulate``/``simulate_batch`` and the method registry;
* ``analysis``: spectra, WSL picking, space-time, Bloch oscillations, error measures;
* ``studies``: design, sweeps, calibration, synthetic experiment, verification;
* ``plotting``: the one figure style and every figure;
* ``pipeline``: config, scenes, files, provenance.

Importing the package does nothing but read its version. All quantities are SI.
"""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("granular-wsl")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0+unknown"
