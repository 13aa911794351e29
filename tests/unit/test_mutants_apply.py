"""Every mutant of benchmarks/mutants.py still applies: its text occurs exactly once in its
module (a refactor that moves or rewords the line would otherwise leave the mutation check
counting a mutant it cannot make)."""
from __future__ import annotations

import sys

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import mutants  # noqa: E402


@pytest.mark.parametrize("m", mutants.MUTANTS, ids=lambda m: m.name)
def test_the_mutant_applies_to_one_place(m):
    path = ROOT / "src" / "granular_wsl" / m.file
    assert path.exists(), f"{m.name}: {m.file} does not exist"
    assert path.read_text().count(m.old) == 1, f"{m.name}: its text is not found exactly once in {m.file}"
    assert m.old != m.new and m.tests


def test_mutant_names_are_unique_and_there_are_at_least_thirty():
    names = [m.name for m in mutants.MUTANTS]
    assert len(set(names)) == len(names) >= 30
