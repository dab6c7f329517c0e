"""Compiled code of the Cosserat rod (Simo-Reissner kinematics, shear and extension, rotary inertia
of all three axes), isotropic circular section.

Layout (a struct of arrays): M nodes x (M, 3); M - 1 links, each a material element (link_on) with
directors d1, d2, d3 (M-1, 3) each and an angular velocity (M-1, 3) in its material frame, or a
gap left by a fracture. A joint is an interior node between two elements.

Modules, bottom up: arrays (the containers, from the state schema rods.cosserat.state), frames
(strains, joint rotation vectors, stages, measures), elastic (energy and its exact gradient),
fracture (an opening crack's moments), loop (one step, the state on entry, a sample, dynamic
relaxation). The time loop is solvers.loop_template; Boundary, FractureRule, Openings,
HistoryBuffers and Clock are the discrete elastic rod's containers (rods.der.kernels).
"""

from .arrays import Constants, Geometry, Inertia, constants, geometry, inertia, shear_coefficient
from .elastic import add_joint_couple, internal_forces
from .fracture import cohesive_forces
from .frames import joint_curvatures, joint_measures, joint_measures_at, rotation_log, update_geometry
from .loop import (advance, constrain_rotations, force_buffers, kinetic_energy, prepare, relax,
                   state_is_bad)

__all__ = ["Constants", "Geometry", "Inertia", "constants", "geometry", "inertia", "shear_coefficient",
           "add_joint_couple", "internal_forces", "cohesive_forces", "joint_curvatures", "joint_measures",
           "joint_measures_at",
           "rotation_log", "update_geometry", "advance", "constrain_rotations", "force_buffers",
           "kinetic_energy", "prepare", "relax", "state_is_bad"]
