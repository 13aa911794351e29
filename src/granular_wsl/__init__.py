"""granular-wsl: Wannier-Stark ladders and Bloch oscillations in 1D granular crystals.

Replicates and extends Shi, Chaunsali, Wu, Yang, "Elastic Wannier-Stark Ladders and Bloch
Oscillations in 1D Granular Crystals", J. Appl. Phys. (2018). Modules are named after what
they compute: ``contact`` (Eq. 1-2), ``chain`` (static state, Eq. 6 band edges), ``linear``
(Eq. 5), ``excitation`` (chirp, GMSP), ``dynamics`` (Eq. 4, 6a/6b), ``spectra`` (PSD), ``wsl``
(ladder peak picking). All quantities are SI.
"""
import os
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("granular-wsl")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0+unknown"


def _clear_stale_numba_cache(cache: "os.PathLike[str] | str | None" = None, current: str | None = None) -> None:
    """numba's on-disk cache (``__pycache__/*.nbi|*.nbc``) is checked against each module's own
    file only: after an edit of ``fast._rhs``, say, the cached machine code of ``radau`` (which
    inlines it) would still load. So the package's numba cache is dropped whenever the code
    fingerprint (``provenance.code_fingerprint``: every ``*.py`` of the package) changes; the
    fingerprint of the cache's code is kept in ``__pycache__/numba-code-fingerprint``. A
    read-only install is left alone."""
    from pathlib import Path

    from .provenance import code_fingerprint

    cache = Path(__file__).resolve().parent / "__pycache__" if cache is None else Path(cache)
    stamp = cache / "numba-code-fingerprint"
    current = code_fingerprint() if current is None else current
    try:
        if stamp.is_file() and stamp.read_text().strip() == current:
            return
        for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(current + "\n")
        os.replace(tmp, stamp)
    except OSError:  # read-only installation: nothing of ours can be stale there
        pass


_clear_stale_numba_cache()
