"""Configuration validation: defaults, scene resolution, and messages that name key, value, fix."""
import copy

import pytest
from conftest import SCHEMA

from granular_wsl.pipeline.config import ConfigError, resolve_scene, validate_config


def _bad(config, mutate):
    cfg = copy.deepcopy(config)
    mutate(cfg)
    with pytest.raises(ConfigError) as err:
        validate_config(cfg, SCHEMA)
    return str(err.value)


def test_shipped_config_is_valid(config):
    assert config["damping_tau_s"] == pytest.approx(12.5e-3)
    assert len(config["chains"]["paper"]["angles_deg"]) == 20


def test_angle_out_of_range(config):
    msg = _bad(config, lambda c: c["chains"]["paper"]["angles_deg"].__setitem__(3, 95.0))
    assert "chains.paper.angles_deg[3]" in msg and "95" in msg and "<= 90" in msg


def test_angle_count_mismatch(config):
    msg = _bad(config, lambda c: c["chains"]["paper"]["angles_deg"].pop())
    assert "n_particles = 21" in msg and "Fix" in msg


def test_unknown_chain_in_scene(config):
    msg = _bad(config, lambda c: c["scenes"]["chirp"].__setitem__("chain", "papr"))
    assert "scenes.chirp.chain" in msg and "'papr'" in msg and "paper" in msg


def test_unknown_key(config):
    msg = _bad(config, lambda c: c["material"].__setitem__("densty", 1.0))
    assert "densty" in msg and "material" in msg


def test_yaml_exponent_pitfall(config):
    msg = _bad(config, lambda c: c["material"].__setitem__("youngs_modulus", "72e9"))
    assert "material.youngs_modulus" in msg and "7.2e+10" in msg


@pytest.mark.parametrize("key", ["density", "youngs_modulus", "radius", "height"])
def test_non_positive_material(config, key):
    msg = _bad(config, lambda c: c["material"].__setitem__(key, 0.0))
    assert f"material.{key}" in msg and "> 0" in msg


def test_poisson_ratio_range(config):
    assert "poisson_ratio" in _bad(config, lambda c: c["material"].__setitem__("poisson_ratio", 0.5))


def test_non_positive_force_and_tau(config):
    assert "precompression_N" in _bad(config, lambda c: c.__setitem__("precompression_N", -5.0))
    assert "damping_tau_s" in _bad(config, lambda c: c.__setitem__("damping_tau_s", 0.0))


def test_simplified_scene_reports_model_error(config):
    s = resolve_scene(config, "chirp_linearised")
    assert s["model"]["contact"] == "linear" and "model_error" in s["products"]
    assert "model_error" not in resolve_scene(config, "chirp")["products"]
