"""The README's Python snippet prints the paper chain's WSLs picked as the pipeline picks them
(``analysis.wsl.pick_wsl_from_modes``), not by mode index: ``freq_hz[[-2, -3, -4]]`` happens to
be WSL1-3 on the paper's chain only (tests/workflow/test_docs.py runs the whole snippet)."""
from __future__ import annotations

import re

from helpers.paper import ROOT

from granular_wsl.analysis import pick_wsl_from_modes
from granular_wsl.physics import Boundary, Material, build_chain, eigenmodes, local_band_edges


def _snippet() -> str:
    text = (ROOT / "README.md").read_text()
    return text.split("The same physics from Python:\n\n```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_picks_wsls_as_the_pipeline_does(capsys):
    code = _snippet()
    assert "pick_wsl_from_modes" in code and "freq_hz[[" not in code
    head = code[: code.index("\n", code.index('print("WSL1..3'))]  # up to the WSL line (no simulation)
    exec(compile(head, "README.md", "exec"), {})
    printed = capsys.readouterr().out.split(":", 1)[1].split()
    quoted = re.search(r'print\("WSL1\.\.3.*#\s*([\d. ]+)$', head, flags=re.M).group(1).split()
    assert printed == quoted  # the comment is what the line prints


def test_mode_index_picking_mislabels_another_chain():
    # a steel chain of 30 contacts at F0 = 50 N: its top modes are not its WSLs
    steel = Material(density=7850.0, youngs_modulus=2.0e11, poisson_ratio=0.29, radius=9.0e-3, height=1.8e-2)
    chain = build_chain("other", [90.0, 10.0, 90.0, 20.0, 90.0, 30.0] + [90.0, 60.0] * 9, steel, 50.0,
                        Boundary(k_actuator=4.2e7, k_wall=1.5e8))
    modes = eigenmodes(chain)
    wsl = [p.freq_hz for p in pick_wsl_from_modes(modes, local_band_edges(chain))]
    assert len(wsl) >= 1 and wsl[0] == modes.freq_hz[-1]  # WSL1 is the top mode here...
    assert not set(modes.freq_hz[[-2, -3, -4]]) & set(wsl)  # ...and the indexed "WSL1..3" are none of them
