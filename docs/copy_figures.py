"""Copy the pipeline's figures shown in README.md and docs/*.md into docs/figures/, downsized.

    snakemake --cores 2 && python docs/copy_figures.py          # refresh the copies
    python docs/copy_figures.py --check                          # exit 1 if a copy is stale

(a figure of measured run times, ``TIMED``, differs on every run: --check only requires its copy)

Which figures: every ``figures/<name>.png`` an image link in README.md or docs/*.md points at;
each comes from ``results/figures/<name>.png``. Copies wider than MAX_WIDTH_PX are resampled
(Lanczos) to that width, and saved without metadata, so the same figure gives the same bytes.
"""
from __future__ import annotations

import argparse
import io
import re
import sys
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "results" / "figures"
TARGET = ROOT / "docs" / "figures"
MAX_WIDTH_PX = 1200
#: figures that plot measured run times: they differ on every run, so --check does not hold them
#: to the current results (their copies are refreshed by this script like the others)
TIMED = {"work_precision.png"}
IMAGE = re.compile(r"!\[[^\]]*\]\((?:docs/)?figures/([A-Za-z0-9_.-]+\.png)\)")


def pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def referenced() -> list[str]:
    """Names of the figures the pages show, sorted."""
    names: set[str] = set()
    for page in pages():
        names.update(IMAGE.findall(page.read_text()))
    return sorted(names)


def small_copy(src: Path) -> bytes:
    with Image.open(src) as im:
        im.load()
        if im.width > MAX_WIDTH_PX:
            height = round(im.height * MAX_WIDTH_PX / im.width)
            im = im.resize((MAX_WIDTH_PX, height), Image.Resampling.LANCZOS)
        if im.mode not in ("RGB", "RGBA"):
            im = im.convert("RGBA")
        buf = io.BytesIO()
        im.save(buf, format="PNG", optimize=True)
        return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare the copies instead of writing them")
    args = ap.parse_args(argv)
    missing = [n for n in referenced() if not (SOURCE / n).exists()]
    if missing:
        print(f"copy_figures: {', '.join(missing)} not in {SOURCE.relative_to(ROOT)}/. "
              "Fix: run `snakemake --cores 2` first.", file=sys.stderr)
        return 1
    stale = []
    TARGET.mkdir(exist_ok=True)
    for name in referenced():
        data = small_copy(SOURCE / name)
        dst = TARGET / name
        if args.check:
            if not dst.exists() or (name not in TIMED and dst.read_bytes() != data):
                stale.append(name)
        else:
            dst.write_bytes(data)
            print(f"docs/figures/{name}: {len(data) / 1024:.0f} kB")
    if stale:
        print(f"copy_figures: stale copies {', '.join(stale)}. Fix: python docs/copy_figures.py", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
