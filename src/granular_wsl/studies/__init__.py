"""Studies built on the lower layers: the Fig. 5 inverse design, parameter sweeps, calibration
against the experiment, the synthetic vibrometer experiment, the cost of a simplified model, and
the verification of the integrators (work-precision, stability) on a problem taken from a scene.
Imports ``physics``, ``integrate`` and ``analysis``; each module is imported on its own
(``from granular_wsl.studies import design``)."""
