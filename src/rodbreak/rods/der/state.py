"""The discrete elastic rod's state and samples, declared once: the Rod's fields, the kernel
containers' arrays (Geometry 'geometry', Inertia 'motion'), the stored state and the history."""

from __future__ import annotations

from ..base import Field, SampleField, StateSchema

STATE = StateSchema((
    Field("positions", "vertex", 3, "f8", "m", "vertex positions", "geometry", "x"),
    Field("velocities", "vertex", 3, "f8", "m/s", "vertex velocities", "motion", "v"),
    Field("twist", "link", 1, "f8", "rad", "material-frame angle of each edge against its reference frame",
          "geometry", "theta"),
    Field("twist_rate", "link", 1, "f8", "rad/s", "rate of the twist angle", "motion", "omega"),
    Field("d1", "link", 3, "f8", "", "reference director of each edge (time-parallel transported)",
          "geometry", "d1"),
    Field("tangents", "link", 3, "f8", "", "unit edge tangents", "geometry", "tangent"),
    Field("link_on", "link", 1, "bool", "", "the link is a material edge (False: a crack's gap)",
          "geometry", "link_on"),
    Field("rest_lengths", "link", 1, "f8", "m", "rest length of each link (0 at a gap)", "geometry",
          "rest_length"),
    Field("reference_twist", "vertex", 1, "f8", "rad", "reference twist at the joints", "geometry", "ref_twist"),
    Field("frozen_vertex", "vertex", 1, "bool", "", "held still (a frozen fragment)", "motion", "frozen_vertex"),
    Field("frozen_link", "link", 1, "bool", "", "the edge does not turn (a frozen fragment)"),
    Field("curvature_binormal", "vertex", 3, "f8", "", "curvature binormal kb (zero at ends and cracks)",
          "geometry", "kb", stored=False, derived=True),
    Field("edge_lengths", "link", 1, "f8", "m", "current edge lengths", "geometry", "length",
          stored=False, derived=True),
))

SAMPLES = (
    SampleField("times", "s", "time", 1, "sample times"),
    SampleField("positions", "m", "vertex", 3, "vertex positions"),
    SampleField("twist", "rad", "link", 1, "twist angles (NaN on a crack's gap before it opened)"),
    SampleField("curvature", "1/m", "vertex", 1, "curvature at the joints", "curvature_per_m"),
    SampleField("twist_density", "rad/m", "vertex", 1, "twist density at the joints and stages",
                "twist_density_rad_per_m"),
    SampleField("energies", "J", "energy", 6, "energies (history.ENERGY_NAMES)"),
)
