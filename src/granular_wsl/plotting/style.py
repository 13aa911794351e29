"""The one figure style of the package.

Agg backend (no display), paper-size figures (J. Appl. Phys. columns: 3.37 in single, 6.69 in
double), one colour map per kind of quantity, and every saved file stamped with the config hash
and package version (PNG tEXt chunks; PDF Subject/Keywords/Creator), so a figure can always be
traced to what made it. Helpers draw on an ``Axes`` and return the artist; they never read files.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .. import __version__  # noqa: E402

SINGLE_COLUMN_IN = 3.37
DOUBLE_COLUMN_IN = 6.69

#: colour maps by quantity: PSD maps (log scale; white = no energy, i.e. the band gaps read
#: as white as in the paper's Fig. 3) and |velocity| space-time maps (dark = at rest)
CMAP_PSD = "magma_r"
CMAP_VELOCITY = "viridis"
#: line colours: simulation, experiment, analytic band edges, chain's chosen angles
COLORS = {"sim": "#1b6ca8", "exp": "#e07b00", "edge": "black", "marker": "#c0142b",
          "acoustic": "#1b6ca8", "optical": "#c0142b", "region": "white", "label": "black"}

STYLE: dict[str, Any] = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "xtick.direction": "out",
    "ytick.direction": "out",
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 150,
    "savefig.dpi": 300,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,
    "image.cmap": CMAP_PSD,
    "pdf.fonttype": 42,
    "svg.hashsalt": "granular-wsl",
}
plt.rcParams.update(STYLE)


def figure(ncols: int = 1, nrows: int = 1, *, width: str | float = "single", aspect: float = 0.75,
           **subplot_kw: Any) -> tuple[Figure, Any]:
    """New figure with constrained layout; width ``single``/``double`` column or inches,
    height = aspect * width."""
    w = {"single": SINGLE_COLUMN_IN, "double": DOUBLE_COLUMN_IN}.get(width, width) if isinstance(width, str) else float(width)
    if isinstance(w, str):
        raise ValueError(f"figure width must be 'single', 'double' or inches, got {width!r}")
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, aspect * w), layout="constrained", **subplot_kw)
    return fig, axes


def panel_label(ax: Axes, text: str) -> None:
    """Bold (a), (b), ... in the top-left corner, outside the axes."""
    ax.text(-0.02, 1.02, f"({text})", transform=ax.transAxes, ha="right", va="bottom",
            fontweight="bold", fontsize=9)


def colorbar(fig: Figure, mappable: Any, ax: Axes | Sequence[Axes], label: str) -> Any:
    cb = fig.colorbar(mappable, ax=ax, pad=0.02, fraction=0.05, aspect=25)
    cb.set_label(label)
    cb.outline.set_linewidth(0.5)
    return cb


def metadata(provenance: Mapping[str, str], title: str) -> tuple[dict[str, str], dict[str, str | None]]:
    """(PNG metadata, PDF metadata) carrying ``config_hash`` and ``package_version``."""
    h = str(provenance.get("config_hash", "unknown"))
    v = str(provenance.get("package_version", __version__))
    stamp = f"config_hash={h}; package_version={v}"
    png = {"Title": title, "Software": f"granular-wsl {v}", "Description": stamp,
           "config_hash": h, "package_version": v}
    pdf: dict[str, str | None] = {"Title": title, "Subject": stamp, "Keywords": stamp,
                                  "Creator": f"granular-wsl {v}", "CreationDate": None}
    return png, pdf


def save(fig: Figure, paths: Iterable[str | os.PathLike[str]], provenance: Mapping[str, str],
         title: str) -> list[Path]:
    """Save ``fig`` to each path (format from the suffix: .png or .pdf) with provenance metadata,
    atomically (temp file + rename), then close it."""
    png_meta, pdf_meta = metadata(provenance, title)
    out = []
    for p in paths:
        path = Path(p)
        path.parent.mkdir(parents=True, exist_ok=True)
        fmt = path.suffix.lstrip(".").lower()
        if fmt not in ("png", "pdf"):
            raise ValueError(f"figure path {path} must end in .png or .pdf")
        tmp = path.with_name(f".{path.name}.part")
        fig.savefig(tmp, format=fmt, metadata=png_meta if fmt == "png" else pdf_meta)
        os.replace(tmp, path)
        out.append(path)
    plt.close(fig)
    return out


def read_png_metadata(path: str | os.PathLike[str]) -> dict[str, str]:
    """Text chunks of a PNG (to check the provenance stamp)."""
    from PIL import Image

    with Image.open(path) as im:
        return dict(im.text)  # type: ignore[attr-defined]
