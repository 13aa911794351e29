"""The Gaussian pulse's centre ``delay_s``: validated (finite, >= 0, or None for 2 FWHM) and
documented, with the envelope at t = 0 the docstring states."""
from __future__ import annotations

import math

import numpy as np
import pytest

from granular_wsl.physics.excitation import GaussianPulse, actuator_displacement


@pytest.mark.parametrize("bad", [math.nan, -1e-4, math.inf, "1e-3"])
def test_a_delay_that_is_not_a_finite_time_is_refused(bad):
    # before: accepted, and a NaN delay made every u0 (and so the whole run) NaN
    with pytest.raises(ValueError, match=r"excitation.delay_s .* finite number >= 0 s"):
        GaussianPulse(1e-9, 20e3, 0.82e-3, delay_s=bad)


@pytest.mark.parametrize("delay, t0", [(None, 2 * 0.82e-3), (0.0, 0.0), (5e-3, 5e-3)])
def test_the_delay_is_the_centre_of_the_pulse(delay, t0):
    p = GaussianPulse(1e-9, 20e3, 0.82e-3, delay_s=delay)
    assert p.t0_s == t0 and p.end_s == pytest.approx(t0 + 2 * 0.82e-3)
    # the envelope peaks at t0: |u0| there is below A and the largest |u0| is within one carrier period
    t = np.linspace(max(0.0, t0 - 1e-3), t0 + 1e-3, 20001)
    u = np.abs(actuator_displacement(p, t))
    assert abs(t[np.argmax(u)] - t0) <= 1 / 20e3 and u.max() <= 1e-9


def test_the_default_delay_starts_the_pulse_at_its_documented_envelope():
    # docstring: default 2 FWHM, where the envelope is 2^-16 of its peak at t = 0; exp(-4 ln2 * 4) exactly
    p = GaussianPulse(1.0, 33.25 / (2 * 0.82e-3), 0.82e-3)  # sin(2 pi f_c (0 - t0)) = sin(-66.5 pi) = -1
    assert abs(float(actuator_displacement(p, 0.0))) == pytest.approx(2.0**-16, rel=1e-9)
    assert "delay_s" in GaussianPulse.__doc__ and "2 FWHM" in GaussianPulse.__doc__


def test_an_actuated_kind_without_a_displacement_amplitude_is_refused_when_made():
    # every actuated kind is scaled by its amplitude_m (scenes, atol): a kind without one fails
    # when its class is made, not in the middle of a run, and is not registered
    from dataclasses import dataclass

    from granular_wsl.physics.excitation import EXCITATIONS, Excitation

    with pytest.raises(TypeError, match="needs a field `amplitude_m: float`.*actuated: ClassVar"):
        @dataclass(frozen=True)
        class Nudge(Excitation):
            kind: str = "nudge_without_amplitude"
            width_s: float = 1e-3
    assert "nudge_without_amplitude" not in EXCITATIONS
