"""Shared fixtures: the paper's chain built from config.yaml, reference tables from data_ref/."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.config import validate_config
from granular_wsl.pipeline.io import read_csv

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


@pytest.fixture(scope="session")
def config() -> dict:
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    return dict(validate_config(cfg, SCHEMA))


@pytest.fixture(scope="session")
def material(config) -> Material:
    return Material.from_config(config["material"])


@pytest.fixture(scope="session")
def paper_chain(config, material):
    return build_chain("paper", config["chains"]["paper"]["angles_deg"], material,
                       config["precompression_N"], Boundary.from_config(config["boundary"]))


@pytest.fixture(scope="session")
def paper_wsl():
    return read_csv(ROOT / "data_ref" / "wsl_frequencies.csv")
