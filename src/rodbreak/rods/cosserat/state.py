"""The Cosserat rod's state and samples, declared once: the CosseratRod's fields, the kernel
containers' arrays (Geometry 'geometry', Inertia 'motion'), the stored state and the history.

Nodes carry positions and velocities; each link (element) carries a director frame Q_j whose rows
are d1, d2, d3 (d3 the section normal, not tied to the tangent: the rod shears), its angular
velocity in the material frame (components along d1, d2, d3) and its twist: the accumulated
rotation about d3, the integral of omega . d3 over time [rad] (zero for a rod built untwisted).
"""

from __future__ import annotations

from ..base import Field, SampleField, StateSchema

STATE = StateSchema((
    Field("positions", "vertex", 3, "f8", "m", "node positions", "geometry", "x"),
    Field("velocities", "vertex", 3, "f8", "m/s", "node velocities", "motion", "v"),
    Field("d1", "link", 3, "f8", "", "first director of each element (row 1 of Q)", "geometry", "d1"),
    Field("d2", "link", 3, "f8", "", "second director of each element (row 2 of Q)", "geometry", "d2"),
    Field("d3", "link", 3, "f8", "", "third director, the section normal (row 3 of Q)", "geometry", "d3"),
    Field("angular_velocity", "link", 3, "f8", "rad/s",
          "angular velocity of each element in its material frame (d1, d2, d3 components)", "motion", "omega"),
    Field("twist", "link", 1, "f8", "rad", "accumulated rotation of each element about its d3", "geometry",
          "theta"),
    Field("link_on", "link", 1, "bool", "", "the link is a material element (False: a crack's gap)",
          "geometry", "link_on"),
    Field("rest_lengths", "link", 1, "f8", "m", "rest length of each link (0 at a gap)", "geometry",
          "rest_length"),
    Field("frozen_vertex", "vertex", 1, "bool", "", "held still (a frozen fragment)", "motion", "frozen_vertex"),
    Field("frozen_link", "link", 1, "bool", "", "the element does not turn (a frozen fragment)"),
    Field("curvature_vector", "vertex", 3, "f8", "rad",
          "rotation vector log(Q_{i-1} Q_i^T) of each joint in the material frame (zero at ends and cracks)",
          "geometry", "phi", stored=False, derived=True),
    Field("edge_lengths", "link", 1, "f8", "m", "current element lengths |x_{j+1} - x_j|", "geometry", "length",
          stored=False, derived=True),
))

SAMPLES = (
    SampleField("times", "s", "time", 1, "sample times"),
    SampleField("positions", "m", "vertex", 3, "node positions"),
    SampleField("twist", "rad", "link", 1, "accumulated rotation of each element about d3 (NaN on a crack's "
                "gap before it opened)"),
    SampleField("curvature", "1/m", "vertex", 1, "bending curvature at the joints", "curvature_per_m"),
    SampleField("twist_density", "rad/m", "vertex", 1, "twist density at the joints and stages",
                "twist_density_rad_per_m"),
    SampleField("energies", "J", "energy", 6, "energies (history.ENERGY_NAMES; stretch includes shear)"),
)
