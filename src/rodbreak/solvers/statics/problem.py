"""The quasi-static problem: the discrete energy at fixed end distance and twist, its DOFs, the
boundary objects' held DOFs and stages, an optional dead end load, the input checks."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...model import fracture
from ...rods.der import kernels
from ...model.boundary import Assembled, Hinged, assemble, end_vertices
from .hessian import eliminate_dofs, interleave, n_dofs
from ...errors import ParameterError
from ...model.material import Material
from ...rods.base import StaticsKernels
from ...rods.der.rod import Rod
from ...rods.der.state import STATE


DEFAULT_ELEMENTS = 50
DEFAULT_TOL = 1e-8           # dimensionless residual, see module docstring
DEFAULT_MAX_ITER = 300       # hard cases (stepping off a lost branch) need a few hundred
STRAIGHT = 1e-9              # a shape deflected less than this times L counts as straight
ROUNDOFF_MARGIN = 4.0        # tol is raised to this times the float64 residual floor


class StaticsError(RuntimeError):
    """The equilibrium solver did not converge; the message gives the residual and a remedy."""


def check_end_distance(end_distance: float, length: float) -> float:
    """end_distance [m] as float, ParameterError unless 0 < D < L."""
    d = float(end_distance)
    if not math.isfinite(d) or not (0.0 < d < length):
        raise ParameterError(f"end_distance must be in (0, L = {length:g} m), got {end_distance!r}")
    return d


def check_twist(twist: float) -> float:
    """twist [rad] as float, ParameterError unless finite."""
    tw = float(twist)
    if not math.isfinite(tw):
        raise ParameterError(f"twist must be a finite angle in rad, got {twist!r}")
    return tw


def max_twist(material: Material, sigma_c: float | None, criterion: str = "paper") -> float:
    """Total twist [rad] at which pure torsion (uniform Tw / L) reaches sigma_c [Pa]."""
    return fracture.yield_twist_density(sigma_c, material, criterion) * material.length


def check_twist_below_yield(material: Material, twist: float, sigma_c: float | None,
                            criterion: str = "paper") -> None:
    """ParameterError if |Tw| / L already exceeds the pure-torsion yield twist density for sigma_c [Pa]."""
    limit = max_twist(material, sigma_c, criterion)
    if abs(twist) >= limit:
        raise ParameterError(
            f"twist must be in (-{limit:.6g}, {limit:.6g}) rad ({math.degrees(limit):.4g} deg): beyond it "
            f"pure torsion alone reaches sigma_c (criterion {criterion!r}); got {twist!r} rad")


def boundary_conditions(twist: float) -> tuple:
    """The experiments' ends: hinged rotary stages at 0 (start) and twist [rad] (end)."""
    return (Hinged("start", twist_angle=0.0), Hinged("end", twist_angle=float(twist)))


def roundoff_residual(material: Material, n_elements: int) -> float:
    """Dimensionless residual floor of float64: positions quantised at eps L make edge forces of eps EA L / h,
    in units of EI / L^2 (about 5e-9 for spaghetti at 50 elements)."""
    return (np.finfo(float).eps * n_elements * material.stretch_stiffness * material.length ** 2
            / material.bending_stiffness)


def fixed_dofs(n_vertices: int) -> np.ndarray:
    """Indices of the DOFs held by the default hinges: both end vertices and the neighbours' z."""
    last = n_vertices - 1
    return np.array([0, 1, 2, 4 * 1 + 2, 4 * (last - 1) + 2, 4 * last, 4 * last + 1, 4 * last + 2])


def statics_boundary(boundary, twist: float) -> tuple:
    """The conditions an equilibrium at twist Tw [rad] holds: boundary_conditions(twist) for None, else
    the given conditions with the stage at the "end" turned on by Tw (ParameterError naming boundary)."""
    if boundary is None:
        return boundary_conditions(twist)
    if isinstance(boundary, (str, bytes)) or not hasattr(boundary, "__iter__"):
        raise ParameterError(f"boundary must be a tuple of boundary conditions (Clamped, Hinged, Pinned, "
                             f"Free), got {boundary!r}")
    conditions = tuple(boundary)
    if not conditions or not all(hasattr(c, "constraints") and hasattr(c, "stages") for c in conditions):
        raise ParameterError(f"boundary must be a tuple of boundary conditions (Clamped, Hinged, Pinned, "
                             f"Free), got {boundary!r}")
    if twist == 0.0:
        return conditions
    out = []
    turned = False
    for condition in conditions:
        if getattr(condition, "end", None) == "end" and getattr(condition, "twist_angle", None) is not None:
            condition = dataclasses.replace(condition, twist_angle=float(condition.twist_angle) + twist)
            turned = True
        out.append(condition)
    if not turned:
        raise ParameterError(f"boundary must grip the twist at the \"end\" (a Clamped end, or a Hinged or "
                             f"Pinned end with a twist_angle) for twist = {twist!r} rad to act")
    return tuple(out)


def _held_dofs(bc: Assembled, n_vertices: int) -> np.ndarray:
    """DOF indices (K,) the constraint rows hold (each row along x, y or z, speed 0), ParameterError naming boundary."""
    fixed = []
    for vertex, normal, speed in zip(bc.con_vertex, bc.con_normal, bc.con_speed):
        axis = int(np.argmax(np.abs(normal)))
        if abs(abs(normal[axis]) - 1.0) > 1e-12:
            raise ParameterError(f"boundary: statics holds vertices along x, y or z only; a constraint on vertex "
                                 f"{vertex} along {np.round(normal, 6).tolist()} (an axis that is not x, y or z)")
        if speed != 0.0:
            raise ParameterError(f"boundary: statics holds the ends still; velocity must be 0, got a speed "
                                 f"{speed!r} m/s at vertex {vertex}")
        fixed.append(4 * int(vertex) + axis)
    if np.any(bc.stage_rate != 0.0):
        raise ParameterError(f"boundary: statics holds the ends still; twist_rate must be 0, got "
                             f"{bc.stage_rate.tolist()} rad/s")
    return np.array(fixed, dtype=np.int64)


def _rigid_motions(rod: Rod) -> tuple[np.ndarray, list[str]]:
    """The rigid-body motions of the rod's shape as DOF vectors (4M-1, 7): translations along x, y, z
    and rotations about x, y, z through vertex 0 (positions / L, the material frames turned with the
    centre line: dtheta_j = axis . t_j), and the turn of all twist angles together; and their names."""
    x = (rod.positions - rod.positions[0]) / rod.material.length
    columns, names = [], []
    for e, name in zip(np.eye(3), "xyz"):
        step = np.zeros(n_dofs(rod.n_vertices))
        interleave(np.broadcast_to(e, x.shape).copy(), np.zeros(rod.n_links), step)
        columns.append(step)
        names.append(f"a translation along {name}")
    for e, name in zip(np.eye(3), "xyz"):
        step = np.zeros(n_dofs(rod.n_vertices))
        interleave(np.cross(e, x), rod.tangents @ e, step)
        columns.append(step)
        names.append(f"a rotation about {name}")
    step = np.zeros(n_dofs(rod.n_vertices))
    step[3::4] = 1.0
    columns.append(step)
    names.append("a turn of all twist angles together")
    return np.array(columns).T, names


def _gauge_dofs(rod: Rod, fixed: np.ndarray, bc: Assembled) -> np.ndarray:
    """DOFs (K,) held to pick one of a continuum of equivalent equilibria where the ends leave an exact
    symmetry of the energy of the isotropic rod: with no stage, the turn of all twist angles together
    (theta_0 held); where every held vertex lies on the x axis and every stage's edge along it
    (pinned or clamped ends, a dead load along x), the rotation of the shape about the x axis (the
    coordinate it moves most, of the vertex farthest from the axis, held). The energy does not
    change along a symmetry, so the reaction of such a DOF vanishes at every equilibrium."""
    held = [] if bc.stage_link.size else [3]
    length = rod.material.length
    on_axis = np.all(np.abs(rod.positions[np.unique(fixed // 4), 1:]) <= 1e-12 * length)
    along_axis = np.all(np.abs(rod.tangents[bc.stage_link, 1:]) <= 1e-12)
    if on_axis and along_axis:
        turn = np.cross((1.0, 0.0, 0.0), rod.positions)     # (M, 3), largest at the bulge
        vertex, axis = np.unravel_index(int(np.argmax(np.abs(turn))), turn.shape)
        if abs(turn[vertex, axis]) > 1e-9 * length:
            held.append(4 * int(vertex) + int(axis))
    return np.array(held, dtype=np.int64)


def _gauge_key(rod: Rod) -> tuple[int, bool]:
    """What _gauge_dofs reads of the shape, for the problem cache: the flat index of the coordinate the
    rotation about x moves most, and whether the shape is off the axis at all."""
    turn = np.abs(np.cross((1.0, 0.0, 0.0), rod.positions))
    index = int(np.argmax(turn))
    return index, bool(turn.flat[index] > 1e-9 * rod.material.length)


def _check_rigid_modes(rod: Rod, fixed: np.ndarray, bc: Assembled) -> None:
    """ParameterError naming boundary unless the held DOFs (K,) and the stages (which hold the twist
    angle of their edge) stop every rigid-body motion of the rod's shape (_rigid_motions) to first order."""
    motions, names = _rigid_motions(rod)
    rows = np.concatenate([fixed, 4 * bc.stage_link + 3]).astype(np.int64)
    _, values, modes = np.linalg.svd(motions[rows], full_matrices=True) if rows.size else (
        None, np.zeros(0), np.eye(motions.shape[1]))
    values = np.concatenate([values, np.zeros(motions.shape[1] - values.size)])
    free = modes[values <= 1e-9 * max(values.max(initial=0.0), 1.0)]   # combinations nothing holds
    moved = np.linalg.norm(motions @ free.T, axis=0) if free.size else np.zeros(0)
    if np.any(moved > 1e-9 * math.sqrt(motions.shape[0])):
        mode = free[int(np.argmax(moved))]
        what = names[int(np.argmax(np.abs(mode)))]
        raise ParameterError(f"boundary leaves the rod free to move as a rigid body ({what} costs no energy): "
                             f"hold more of its ends (a Clamped end, or Pinned or Hinged ends at both)")


def _end_load(rod: Rod, fixed: np.ndarray, end_load: float | None) -> float | None:
    """The dead end load [N] as float (None or 0: none), ParameterError unless the last vertex is free along x."""
    if end_load is None:
        return None
    load = float(end_load)
    if not math.isfinite(load):
        raise ParameterError(f"end_load must be a finite force in N, got {end_load!r}")
    if load == 0.0:
        return None
    vertex, _, _ = end_vertices(rod, "end")
    if np.any(fixed == 4 * vertex):
        raise ParameterError("end_load needs an end free to move along x (boundary Free(\"end\")); the end "
                             "vertex is held there")
    return load


#: the arrays statics moves and carries: the state fields the rod model's geometry container takes,
#: but those a problem fixes (which links are edges, their rest lengths), by their kernel names
STATE_FIELDS = tuple(f for f in STATE.in_container("geometry") if f.name not in ("link_on", "rest_lengths"))


class _StateMethods:
    """What statics does with a state (the fields: _State)."""

    @classmethod
    def of_rod(cls, rod: Rod) -> "_State":
        """Copy of a rod's state arrays."""
        return cls(**{f.kernel: getattr(rod, f.name).copy() for f in STATE_FIELDS})

    def store(self, rod: Rod) -> None:
        """Write the state into a rod's arrays (the derived ones, recomputed by update_frames, left out)."""
        for f in STATE_FIELDS:
            if not f.derived:
                getattr(rod, f.name)[...] = getattr(self, f.kernel)

    def geometry(self, link_on: np.ndarray, rest_length: np.ndarray) -> kernels.Geometry:
        """The state as the compiled code reads it (its own arrays)."""
        return kernels.frames_of(**vars(self), link_on=link_on, rest_length=rest_length)

    def moved(self, dx: np.ndarray, dtheta: np.ndarray, link_on: np.ndarray,
              rest_length: np.ndarray) -> "_State":
        """A new state moved by dx (M, 3) [m], dtheta (M-1,) [rad], frames time-parallel transported."""
        new = _State(**{name: value.copy() for name, value in vars(self).items()})
        new.x, new.theta = self.x + dx, self.theta + dtheta
        kernels.update_frames(new.geometry(link_on, rest_length))
        return new


#: positions x (M, 3) [m], twist angles theta (M-1,) [rad] and the frames transported with them
#: (d1, tangent, length, kb, ref_twist): the fields STATE_FIELDS, by their kernel names
_State = dataclasses.make_dataclass("_State", [(f.kernel, np.ndarray) for f in STATE_FIELDS],
                                    bases=(_StateMethods,))
_State.__module__ = __name__


#: problems kept by _Problem.build, oldest dropped first
BUILT_PROBLEMS = 8
_BUILT: dict = {}


@dataclass
class _Problem:
    """The discrete energy at fixed end distance and twist: constants and boundary arrays."""

    material: Material
    link_on: np.ndarray
    rest_length: np.ndarray
    stiffness: np.ndarray
    stages: kernels.Boundary  # the rotary stages (no velocity constraints in statics)
    fixed: np.ndarray
    dof_scale: np.ndarray     # residual scale per DOF (EI / L^2 for positions, EI / L for angles)
    dof_length: np.ndarray    # natural size of each DOF (L for positions, 1 rad for angles)
    energy_scale: float       # EI / L [J]
    roundoff: float           # dimensionless residual float64 roundoff of the stretch forces allows
    load: float | None = None  # dead compressive load [N] on the last vertex along -x (a Free end), or None
    solver: StaticsKernels | None = None  # the rod model's energy, gradient and Hessian (RodModel.statics)

    @classmethod
    def build(cls, rod: Rod, boundary: tuple, end_load: float | None = None) -> "_Problem":
        """The problem for a rod (its material, rest lengths) under the given boundary conditions
        (held DOFs from their constraints, stages from their stages) and dead end load [N];
        the last few are kept (a loading path solves dozens of equilibria of one problem)."""
        key = (rod.model.name, rod.material, tuple(boundary), rod.rest_lengths.tobytes(), rod.link_on.tobytes(),
               _gauge_key(rod))
        if end_load is not None:
            key += (float(end_load),)
        problem = _BUILT.get(key)
        if problem is None:
            problem = cls._build(rod, boundary, end_load)
            if len(_BUILT) >= BUILT_PROBLEMS:
                _BUILT.pop(next(iter(_BUILT)))
            _BUILT[key] = problem
        return problem

    @classmethod
    def _build(cls, rod: Rod, boundary: tuple, end_load: float | None = None) -> "_Problem":
        """A new problem for the rod under the boundary conditions (ParameterError naming boundary
        where statics cannot hold them: a moving end, a rigid-body motion left free)."""
        mat = rod.material
        bc = assemble(rod, boundary)
        fixed = _held_dofs(bc, rod.n_vertices)
        load = _end_load(rod, fixed, end_load)
        gauge = _gauge_dofs(rod, fixed, bc)
        if gauge.size:
            fixed = np.concatenate([fixed, gauge])
        _check_rigid_modes(rod, fixed, bc)
        ei, length = mat.bending_stiffness, mat.length
        n = n_dofs(rod.n_vertices)
        scale = np.full(n, ei / length ** 2)
        scale[3::4] = ei / length
        size = np.full(n, length)
        size[3::4] = 1.0
        return cls(mat, rod.link_on.copy(), rod.rest_lengths.copy(),
                   np.array([mat.stretch_stiffness, ei, mat.twist_stiffness]),
                   kernels.stages_only(bc.stage_link, bc.stage_axis, bc.stage_angle, bc.stage_sign),
                   fixed, scale, size, ei / length, roundoff_residual(mat, rod.n_links), load,
                   rod.model.statics())

    def evaluate(self, state: _State) -> tuple[float, np.ndarray, np.ndarray]:
        """(energy [J], gradient over DOFs with fixed ones zeroed (4M-1,), vertex forces (M, 3) [N])."""
        force = np.zeros_like(state.x)
        torque = np.zeros_like(state.theta)
        energy = np.zeros(kernels.N_ENERGY)
        self.solver.internal_forces(state.geometry(self.link_on, self.rest_length), self.stiffness,
                                    self.stages, force, torque, energy)
        gradient = np.empty(n_dofs(state.x.shape[0]))
        interleave(-force, -torque, gradient)
        total = float(energy[2:5].sum())
        if self.load is not None:   # the dead load -P e_x on the last vertex: potential P x_end
            last = state.x.shape[0] - 1
            gradient[4 * last] += self.load
            total += self.load * float(state.x[last, 0])
        gradient[self.fixed] = 0.0
        return total, gradient, force

    def hessian(self, state: _State) -> np.ndarray:
        """Banded Hessian (2 BANDWIDTH + 1, 4M-1) with the fixed DOFs eliminated (identity rows and columns)."""
        band = np.empty((2 * self.solver.bandwidth + 1, n_dofs(state.x.shape[0])))
        self.solver.assemble_hessian(state.geometry(self.link_on, self.rest_length), self.stiffness,
                                     self.stages.stage_link, band)
        eliminate_dofs(band, self.fixed)
        return band

    def measures(self, rod: Rod) -> tuple[np.ndarray, np.ndarray]:
        """Curvature [1/m] and twist density [rad/m] per vertex (M,), as dynamics.twist_density gives them."""
        curvature = np.zeros(rod.n_vertices)
        density = np.zeros(rod.n_vertices)
        kernels.joint_measures(rod.geometry(), self.stages, curvature, density)
        return curvature, density

    def residual(self, gradient: np.ndarray) -> float:
        """Dimensionless residual max |g| / scale over the free DOFs."""
        return float(np.max(np.abs(gradient) / self.dof_scale))

