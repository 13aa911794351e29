"""The scene products: the schema's enum (what a config may name) and the stage files'
registrations (``PRODUCTS["<name>"] = ...``, what a rule provides) name the same products, each
registered once, so a product added to one and not the other fails here, not in a user's run."""
from __future__ import annotations

import re
from collections import Counter

import yaml
from conftest import ROOT

REGISTRATION = re.compile(r'^PRODUCTS\["(\w+)"\]\s*=', re.MULTILINE)


def _registered() -> Counter:
    return Counter(m.group(1) for f in sorted((ROOT / "workflow" / "rules").glob("*.smk"))
                   for m in REGISTRATION.finditer(f.read_text()))


def test_every_product_of_the_schema_is_registered_once_by_a_stage_file():
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "scene.schema.yaml").read_text())
    enum = schema["properties"]["products"]["items"]["enum"]
    registered = _registered()
    assert sorted(registered) == sorted(enum), (sorted(registered), sorted(enum))
    assert all(n == 1 for n in registered.values()), registered


def test_the_registration_pattern_finds_what_the_stage_files_hold():
    # the regex above must see real registrations (a renamed registry would make the test vacuous)
    text = (ROOT / "workflow" / "rules" / "analysis.smk").read_text()
    assert 'PRODUCTS["psd"]' in text and "psd" in _registered()
