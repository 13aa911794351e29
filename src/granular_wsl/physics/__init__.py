"""The physics of the paper: material and boundary parameters, the Hertz contact law of two
crossed cylinders (Eq. 1-2), the statically compressed chain and its local band edges (Eq. 6),
linear modes (Eq. 5), the excitations (``excitation.EXCITATIONS``), the equations of motion (Eq. 4 with
6a/6b) and their energy. Lowest layer: imports nothing else of the package."""
from .chain import (
                     Chain,
                     build_chain,
                     chain_from_table,
                     dimer_band_edges,
                     local_band_edges,
)
from .contact import Eccentricity, hertz_beta, linear_stiffness, static_overlap
from .energy import energy
from . import excitation as _excitation
from .excitation import *  # noqa: F403 (every excitation kind and its helpers: excitation.__all__)
from .linear import Eigenmodes, eigenmodes, max_frequency_hz, stiffness_matrix
from .motion import (
                     Model,
                     contacts_open_fraction,
                     hertz_dynamic_force,
                     linear_wall_force_per_metre,
                     make_jacobian,
                     make_rhs,
                     tangent_stiffness,
                     velocity_scale,
                     wall_force,
)
from .params import Boundary, Material

__all__ = [*_excitation.__all__, "Boundary", "Chain", "Eccentricity", "Eigenmodes", "Material",
           "Model", "build_chain", "chain_from_table", "contacts_open_fraction",
           "dimer_band_edges", "eigenmodes", "energy", "hertz_beta", "hertz_dynamic_force",
           "linear_stiffness", "linear_wall_force_per_metre", "local_band_edges", "make_jacobian", "make_rhs",
           "max_frequency_hz", "static_overlap", "stiffness_matrix", "tangent_stiffness", "velocity_scale",
           "wall_force"]
