"""Compiled code of the discrete elastic rod (Bergou et al. 2008/2010), isotropic section.

Layout (a struct of arrays): M vertices x (M, 3); M - 1 links between consecutive vertices,
each either a material edge (link_on[j] = True) or a gap left by a fracture. Each edge j has a
twist angle theta[j] of its material frame against a reference frame (d1[j], t[j] x d1[j])
carried by time-parallel transport. A joint is an interior vertex i whose two links i-1 and i
are both edges; it carries the curvature binormal kb[i] and the reference twist ref_twist[i].

Modules, bottom up: arrays (the named containers every compiled function takes, built from the
state schema rods.der.state, and their builders), frames (tangents, transport, curvature and twist
density), elastic (each energy term with its gradient and Hessian), fracture (how an opening crack
sheds its moments), loop (one step, the state on entry, a sample: the time loop itself is
solvers.loop_template). rods.layout holds the shared constants and rods.jit says how kernels are
compiled (cached on disk; an inner kernel, such as verlet_step or cross3, is
callable only from other kernels).
"""

from .arrays import (Boundary, Clock, Constants, FractureRule, Geometry, HistoryBuffers, Inertia, Openings,
                     boundary, clock, constants, fracture_rule, frames_of, geometry, history_buffers,
                     inertia, no_fracture, no_openings, openings, stages_only, tail)
from .elastic import (BANDWIDTH, DOF_PER_VERTEX, add_joint_moment, assemble_hessian, deinterleave,
                      eliminate_dofs, interleave, internal_forces)
from .fracture import (COH_EB0, COH_END_STEP, COH_ET0, COH_LAST_Q, COH_LAST_SCALE, COH_START, COH_T0,
                       COH_VERTEX, COH_WORK, N_COH_REAL, cohesive_forces, release_scale)
from .frames import (cross3, joint_curvature, joint_curvature_squared, joint_curvatures, joint_measures,
                     joint_measures_at,
                     joint_twist, joint_twist_density, signed_angle, stage_offset, stage_twist, transport,
                     update_frames, wrap_near)
from ...layout import (E_BEND, E_DISSIPATED, E_KIN_ROT, E_KIN_TRANS, E_STRETCH, E_TWIST, FAST, MAX_STRAIN,
                       N_ENERGY, STATUS_BLOWUP, STATUS_NONFINITE, STATUS_OK, STATUS_OPENED, STATUS_STOPPED)
from .loop import apply_constraints, force_buffers, kinetic_energy, prepare, state_is_bad, verlet_step

__all__ = ["Boundary", "Clock", "Constants", "FractureRule", "Geometry", "HistoryBuffers", "Inertia",
           "Openings", "boundary", "clock", "constants", "fracture_rule", "frames_of", "geometry",
           "history_buffers", "inertia", "no_fracture", "no_openings", "openings", "stages_only",
           "tail", "BANDWIDTH", "DOF_PER_VERTEX", "add_joint_moment", "assemble_hessian",
           "deinterleave", "eliminate_dofs", "interleave", "internal_forces", "COH_EB0",
           "COH_END_STEP", "COH_ET0", "COH_LAST_Q", "COH_LAST_SCALE", "COH_START", "COH_T0",
           "COH_VERTEX", "COH_WORK", "N_COH_REAL", "cohesive_forces", "release_scale",
           "cross3", "joint_curvature", "joint_curvature_squared", "joint_curvatures", "joint_measures",
           "joint_measures_at", "joint_twist",
           "joint_twist_density", "signed_angle", "stage_offset", "stage_twist", "transport", "update_frames",
           "wrap_near", "E_BEND", "E_DISSIPATED", "E_KIN_ROT", "E_KIN_TRANS", "E_STRETCH",
           "E_TWIST", "FAST", "MAX_STRAIN", "N_ENERGY", "STATUS_BLOWUP", "STATUS_NONFINITE",
           "STATUS_OK", "STATUS_OPENED", "STATUS_STOPPED", "apply_constraints", "force_buffers",
           "kinetic_energy", "prepare", "state_is_bad", "verlet_step"]
