"""The named containers of the Cosserat rod's compiled code (NamedTuples of the rod's own arrays),
built from the state schema rods.cosserat.state; the model-independent ones (Boundary,
FractureRule, Openings, HistoryBuffers, Clock) are the discrete elastic rod's (rods.der.kernels).

Shapes: M nodes, M - 1 links (elements or gaps).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..state import STATE


#: the configuration: nodes, directors, strains
Geometry = STATE.container("Geometry", "geometry", (
    ("strain", "shear and extension strains sigma = Q (x_{j+1} - x_j) / h_j - e3 (M-1, 3), material frame"),
    ("inv_rest_length", "1 / h_j (M-1,) [1/m] (0 at gaps)"),
    ("inv_voronoi", "1 / D_i, D_i = (h_{i-1} + h_i) / 2 at joints (M,) [1/m] (0 elsewhere)")),
    __name__, "Cosserat rod")

#: velocities, masses, rotary inertias and what is held still
Inertia = STATE.container("Inertia", "motion", (
    ("vertex_mass", "lumped masses (M,) [kg]"),
    ("link_inertia", "rotary inertias rho h (I, I, J) of the elements (M-1, 3) [kg m^2]"),
    ("inv_mass", "1 / vertex_mass (M,) [1/kg], 0 for a massless or frozen node"),
    ("inv_inertia", "1 / link_inertia (M-1, 3), 0 where the element does not turn (a gap, a frozen element)")),
    __name__, "Cosserat rod")


class Constants(NamedTuple):
    """Material constants of the Cosserat rod's dynamics."""

    shear: np.ndarray       # (3,) alpha G A, alpha G A, E A [N]: stiffness of sigma
    bend: np.ndarray        # (3,) E I, E I, G J [N m^2]: stiffness of the curvatures
    twist_damping: float    # b of paper Eq. 1b [1/s]: omega_3' = -2 b omega_3


def shear_coefficient(poisson_ratio: float) -> float:
    """Timoshenko's shear coefficient of a circular section, 6 (1 + nu) / (7 + 6 nu)."""
    return 6.0 * (1.0 + poisson_ratio) / (7.0 + 6.0 * poisson_ratio)


def constants(material) -> Constants:
    """The Constants of a Material."""
    alpha = shear_coefficient(material.poisson_ratio)
    ga = alpha * material.shear_modulus * material.area
    return Constants(np.array([ga, ga, material.stretch_stiffness]),
                     np.array([material.bending_stiffness, material.bending_stiffness, material.twist_stiffness]),
                     float(material.twist_damping))


def geometry(rod) -> Geometry:
    """The Geometry of a CosseratRod (its own arrays; strains and inverse lengths new)."""
    edge = rod.link_on & (rod.rest_lengths > 0.0)
    inv_rest = np.divide(1.0, rod.rest_lengths, out=np.zeros(rod.n_links), where=edge)
    inv_vor = np.zeros(rod.n_vertices)
    joint = edge[:-1] & edge[1:]
    inv_vor[1:-1][joint] = 2.0 / (rod.rest_lengths[:-1] + rod.rest_lengths[1:])[joint]
    return Geometry(x=rod.positions, d1=rod.d1, d2=rod.d2, d3=rod.d3, theta=rod.twist, link_on=rod.link_on,
                    rest_length=rod.rest_lengths, phi=rod.curvature_vector, length=rod.edge_lengths,
                    strain=np.zeros((rod.n_links, 3)), inv_rest_length=inv_rest, inv_voronoi=inv_vor)


def inertia(rod) -> Inertia:
    """The Inertia of a CosseratRod (velocities its own arrays, masses computed)."""
    mass, rotary = rod.vertex_mass, rod.link_inertia
    inv_mass = np.divide(1.0, mass, out=np.zeros_like(mass), where=(mass > 0.0) & ~rod.frozen_vertex)
    moving = (rod.link_on & ~rod.frozen_link)[:, None] & (rotary > 0.0)
    inv_rotary = np.divide(1.0, rotary, out=np.zeros_like(rotary), where=moving)
    return Inertia(v=rod.velocities, omega=rod.angular_velocity, frozen_vertex=rod.frozen_vertex,
                   vertex_mass=mass, link_inertia=rotary, inv_mass=inv_mass, inv_inertia=inv_rotary)
