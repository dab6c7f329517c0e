"""The named containers the compiled code reads and writes, and the one place they are built.

Each is a NamedTuple of arrays (and a few scalars): numba passes it to a compiled function as one
argument and its fields compile to direct array accesses. The arrays are the Python objects'
own (views, not copies), so what the compiled loop writes lands in the Rod, the boundary
conditions' stage angles and the history buffers.

Shapes: M vertices, M - 1 links, S stages, R constraint rows, K opening cracks, n samples.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..state import STATE


#: the configuration and its frames, what the elastic energy depends on
Geometry = STATE.container("Geometry", "geometry", (
    ("ref_cos", "cos(ref_twist) (M,), kept with it by update_frames"),
    ("ref_sin", "sin(ref_twist) (M,)"),
    ("inv_length", "1 / length (M-1,) [1/m], kept with it by update_frames (0 at gaps)"),
    ("inv_rest_length", "1 / rest_length (M-1,) [1/m] (0 at gaps)"),
    ("inv_joint_length", "1 / (lbar_{i-1} + lbar_i) at joints (M,) [1/m] (0 elsewhere)")),
    __name__, "discrete elastic rod")

#: velocities, masses and what is held still
Inertia = STATE.container("Inertia", "motion", (
    ("vertex_mass", "lumped masses (M,) [kg]"),
    ("link_inertia", "polar moments of the edges (M-1,) [kg m^2]"),
    ("inv_mass", "1 / vertex_mass (M,) [1/kg], 0 for a massless or frozen vertex"),
    ("inv_inertia", "1 / link_inertia (M-1,), 0 where the link does not turn (a gap, a frozen link)")),
    __name__, "discrete elastic rod")


class Constants(NamedTuple):
    """Material constants of the dynamics."""

    stiffness: np.ndarray   # (3,) EA [N], EI [N m^2], GJ [N m^2]
    twist_damping: float    # b of paper Eq. 1b [1/s]


class Boundary(NamedTuple):
    """Boundary conditions: velocity constraints on vertices, rotary stages on end edges."""

    con_vertex: np.ndarray  # (R,) constrained vertex of each row
    con_normal: np.ndarray  # (R, 3) unit direction of each row
    con_speed: np.ndarray   # (R,) prescribed velocity component [m/s]
    stage_link: np.ndarray  # (S,) edge each stage holds
    stage_axis: np.ndarray  # (S, 3) direction the stage angle is measured from
    stage_angle: np.ndarray  # (S,) stage angles [rad] (advanced by the loop)
    stage_rate: np.ndarray  # (S,) stage angular speeds [rad/s]
    stage_sign: np.ndarray  # (S,) +1 at the start end, -1 at the far end


class FractureRule(NamedTuple):
    """Which joints may break and when (kernels.fracture)."""

    on: bool                   # check the rule at all
    candidate: np.ndarray      # (M,) bool: joints where a crack is admissible
    inv_sigma_c2: np.ndarray   # (M,) 1 / sigma_c^2 per vertex [1/Pa^2]
    code: int                  # stress criterion (fracture.CRITERIA)
    youngs: float              # E [Pa]
    shear: float               # mu [Pa]
    radius: float              # r [m]
    ring: np.ndarray           # (M, n) stresses of the last n checks [Pa] (n = 1: instantaneous)
    ring_sum: np.ndarray       # (M,) their sums [Pa]
    ring_info: np.ndarray      # (2,) int: next slot, last step recorded


class Openings(NamedTuple):
    """Cracks running through their sections (kernels.fracture.cohesive_forces)."""

    steps: np.ndarray     # (K, 2) int: joint vertex, global step at which it is through
    start: np.ndarray     # (K, N_COH_REAL): moments m0 (3) [J], T0 [J], Eb0, Et0 [J], start time [s]
    state: np.ndarray     # (K, 3): work released [J], last Q [J], last scale
    opening_time: float   # tau_o [s]


class HistoryBuffers(NamedTuple):
    """Where the loop writes its samples: all fields, or (full = False) only times and curvature,
    the other arrays then one row of scratch."""

    times: np.ndarray          # (n,) [s]
    positions: np.ndarray      # (n, M, 3) [m]
    twist: np.ndarray          # (n, M-1) [rad]
    curvature: np.ndarray      # (n, M) [1/m]
    twist_density: np.ndarray  # (n, M) [rad/m]
    energies: np.ndarray       # (n, N_ENERGY) [J]
    full: bool                 # every field recorded


class Clock(NamedTuple):
    """Which steps a call of the loop takes and when it samples."""

    t0: float               # time of global step 0 [s]
    dt: float               # time step [s]
    step0: int              # global step on entry
    n_steps: int            # global step to stop at
    sample_every: int       # sample at global steps divisible by this
    check_every: int        # blow-up check interval [steps]
    skip_entry_sample: bool  # do not sample the entry step (it ended the previous call)


def geometry(rod) -> Geometry:
    """The Geometry of a Rod (its own arrays; the cosine and sine of its reference twist new)."""
    return frames_of(rod.positions, rod.twist, rod.d1, rod.tangents, rod.edge_lengths,
                     rod.curvature_binormal, rod.reference_twist, rod.link_on, rod.rest_lengths)


def frames_of(x, theta, d1, tangent, length, kb, ref_twist, link_on, rest_length) -> Geometry:
    """A Geometry of these arrays (see Geometry), with cos and sin of ref_twist and the inverse
    lengths computed."""
    edge = link_on & (rest_length > 0.0)
    inv_length = np.divide(1.0, length, out=np.zeros(length.shape), where=edge & (length > 0.0))
    inv_rest = np.divide(1.0, rest_length, out=np.zeros(rest_length.shape), where=edge)
    inv_joint = np.zeros(ref_twist.shape)
    joint = edge[:-1] & edge[1:]
    inv_joint[1:-1][joint] = 1.0 / (rest_length[:-1] + rest_length[1:])[joint]
    return Geometry(x=x, theta=theta, d1=d1, tangent=tangent, length=length, kb=kb, ref_twist=ref_twist,
                    link_on=link_on, rest_length=rest_length, ref_cos=np.cos(ref_twist),
                    ref_sin=np.sin(ref_twist), inv_length=inv_length, inv_rest_length=inv_rest,
                    inv_joint_length=inv_joint)


def inertia(rod) -> Inertia:
    """The Inertia of a Rod (velocities its own arrays, masses computed)."""
    mass, inertia = rod.vertex_mass, rod.link_inertia
    inv_mass = np.divide(1.0, mass, out=np.zeros_like(mass), where=(mass > 0.0) & ~rod.frozen_vertex)
    moving = rod.link_on & ~rod.frozen_link & (inertia > 0.0)
    inv_inertia = np.divide(1.0, inertia, out=np.zeros_like(inertia), where=moving)
    return Inertia(v=rod.velocities, omega=rod.twist_rate, frozen_vertex=rod.frozen_vertex,
                   vertex_mass=mass, link_inertia=inertia, inv_mass=inv_mass, inv_inertia=inv_inertia)


def constants(material) -> Constants:
    """The Constants of a Material."""
    return Constants(np.array(material.stiffnesses, dtype=float), float(material.twist_damping))


def boundary(bc) -> Boundary:
    """The Boundary of assembled boundary conditions (boundary.Assembled; its own arrays)."""
    return Boundary(bc.con_vertex, bc.con_normal, bc.con_speed, bc.stage_link, bc.stage_axis,
                    bc.stage_angle, bc.stage_rate, bc.stage_sign)


def stages_only(stage_link, stage_axis, stage_angle, stage_sign) -> Boundary:
    """A Boundary with stages and no velocity constraints (statics)."""
    return Boundary(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0),
                    np.asarray(stage_link, dtype=np.int64), np.asarray(stage_axis, dtype=float),
                    np.asarray(stage_angle, dtype=float), np.zeros(len(stage_link)),
                    np.asarray(stage_sign, dtype=float))


def fracture_rule(candidate: np.ndarray, inv_sigma_c2: np.ndarray, code: int, material,
                  ring: np.ndarray, ring_sum: np.ndarray, ring_info: np.ndarray) -> FractureRule:
    """A FractureRule that is checked: candidates and 1 / sigma_c^2 per vertex (M,), the averaging ring."""
    return FractureRule(True, candidate, inv_sigma_c2, int(code), float(material.youngs_modulus),
                        float(material.shear_modulus), float(material.radius), ring, ring_sum,
                        ring_info)


def no_fracture(n_vertices: int) -> FractureRule:
    """A FractureRule that is never checked."""
    return FractureRule(False, np.zeros(n_vertices, dtype=np.bool_), np.ones(n_vertices), 0, 0.0,
                        0.0, 0.0, np.zeros((n_vertices, 1)), np.zeros(n_vertices),
                        np.zeros(2, dtype=np.int64))


def openings(steps: np.ndarray, start: np.ndarray, state: np.ndarray, opening_time: float) -> Openings:
    """Openings from their arrays (K, 2) int, (K, N_COH_REAL), (K, 3) and tau_o [s]."""
    return Openings(np.asarray(steps, dtype=np.int64), start, state, float(opening_time))


def no_openings() -> Openings:
    """No crack opening."""
    from .fracture import N_COH_REAL

    return Openings(np.zeros((0, 2), dtype=np.int64), np.zeros((0, N_COH_REAL)), np.zeros((0, 3)), 1.0)


def history_buffers(n_samples: int, n_vertices: int, full: bool = True) -> HistoryBuffers:
    """Zeroed buffers for n_samples samples of a rod of n_vertices (full = False: times and
    curvature only, for a run that needs no more, such as the companion run behind C)."""
    from ...layout import N_ENERGY

    rows = n_samples if full else 1
    return HistoryBuffers(np.zeros(n_samples), np.zeros((rows, n_vertices, 3)),
                          np.zeros((rows, n_vertices - 1)), np.zeros((n_samples, n_vertices)),
                          np.zeros((rows, n_vertices)), np.zeros((rows, N_ENERGY)), bool(full))


def tail(buffers: HistoryBuffers, start: int) -> HistoryBuffers:
    """The full buffers from sample `start` on (views)."""
    if not buffers.full:
        raise ValueError("tail needs full history buffers")
    return HistoryBuffers(*(array[start:] for array in buffers[:-1]), True)


def clock(t0: float, dt: float, step0: int, n_steps: int, sample_every: int, check_every: int,
          skip_entry_sample: bool) -> Clock:
    """A Clock with its scalars in the types the compiled loop was built for."""
    return Clock(float(t0), float(dt), int(step0), int(n_steps), int(sample_every),
                 int(check_every), bool(skip_entry_sample))
