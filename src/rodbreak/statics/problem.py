"""The quasi-static problem: the discrete energy at fixed end distance and twist, its DOFs, the
hinged ends, the input checks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import fracture, kernels
from ..boundary import Hinged, assemble
from ..hessian import BANDWIDTH, assemble_hessian, eliminate_dofs, interleave, n_dofs
from ..material import Material, ParameterError
from ..rod import Rod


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
    """Indices of the DOFs held by the hinges: both end vertices and the neighbours' z."""
    last = n_vertices - 1
    return np.array([0, 1, 2, 4 * 1 + 2, 4 * (last - 1) + 2, 4 * last, 4 * last + 1, 4 * last + 2])


@dataclass
class _State:
    """Positions (M, 3) [m], twist angles (M-1,) [rad] and the frames transported with them."""

    x: np.ndarray
    theta: np.ndarray
    d1: np.ndarray
    tangent: np.ndarray
    length: np.ndarray
    kb: np.ndarray
    ref_twist: np.ndarray

    @classmethod
    def of_rod(cls, rod: Rod) -> "_State":
        """Copy of a rod's state arrays."""
        return cls(rod.positions.copy(), rod.twist.copy(), rod.d1.copy(), rod.tangents.copy(),
                   rod.edge_lengths.copy(), rod.curvature_binormal.copy(), rod.reference_twist.copy())

    def geometry(self, link_on: np.ndarray, rest_length: np.ndarray) -> kernels.Geometry:
        """The state as the compiled code reads it (its own arrays)."""
        return kernels.frames_of(self.x, self.theta, self.d1, self.tangent, self.length, self.kb,
                                 self.ref_twist, link_on, rest_length)

    def moved(self, dx: np.ndarray, dtheta: np.ndarray, link_on: np.ndarray,
              rest_length: np.ndarray) -> "_State":
        """A new state moved by dx (M, 3) [m], dtheta (M-1,) [rad], frames time-parallel transported."""
        new = _State(self.x + dx, self.theta + dtheta, self.d1.copy(), self.tangent.copy(),
                     self.length.copy(), self.kb.copy(), self.ref_twist.copy())
        kernels.update_frames(new.geometry(link_on, rest_length))
        return new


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

    @classmethod
    def build(cls, rod: Rod, boundary: tuple) -> "_Problem":
        """The problem for a rod (its material, rest lengths) under the given boundary conditions;
        the last few are kept (a loading path solves dozens of equilibria of one problem)."""
        key = (rod.material, tuple(boundary), rod.rest_lengths.tobytes(), rod.link_on.tobytes())
        problem = _BUILT.get(key)
        if problem is None:
            problem = cls._build(rod, boundary)
            if len(_BUILT) >= BUILT_PROBLEMS:
                _BUILT.pop(next(iter(_BUILT)))
            _BUILT[key] = problem
        return problem

    @classmethod
    def _build(cls, rod: Rod, boundary: tuple) -> "_Problem":
        """A new problem for the rod under the boundary conditions."""
        mat = rod.material
        bc = assemble(rod, boundary)
        ei, length = mat.bending_stiffness, mat.length
        n = n_dofs(rod.n_vertices)
        scale = np.full(n, ei / length ** 2)
        scale[3::4] = ei / length
        size = np.full(n, length)
        size[3::4] = 1.0
        return cls(mat, rod.link_on.copy(), rod.rest_lengths.copy(),
                   np.array([mat.stretch_stiffness, ei, mat.twist_stiffness]),
                   kernels.stages_only(bc.stage_link, bc.stage_axis, bc.stage_angle, bc.stage_sign),
                   fixed_dofs(rod.n_vertices), scale, size, ei / length, roundoff_residual(mat, rod.n_links))

    def evaluate(self, state: _State) -> tuple[float, np.ndarray, np.ndarray]:
        """(energy [J], gradient over DOFs with fixed ones zeroed (4M-1,), vertex forces (M, 3) [N])."""
        force = np.zeros_like(state.x)
        torque = np.zeros_like(state.theta)
        energy = np.zeros(kernels.N_ENERGY)
        kernels.internal_forces(state.geometry(self.link_on, self.rest_length), self.stiffness,
                                self.stages, force, torque, energy)
        gradient = np.empty(n_dofs(state.x.shape[0]))
        interleave(-force, -torque, gradient)
        gradient[self.fixed] = 0.0
        return float(energy[2:5].sum()), gradient, force

    def hessian(self, state: _State) -> np.ndarray:
        """Banded Hessian (2 BANDWIDTH + 1, 4M-1) with the fixed DOFs eliminated (identity rows and columns)."""
        band = np.empty((2 * BANDWIDTH + 1, n_dofs(state.x.shape[0])))
        assemble_hessian(state.geometry(self.link_on, self.rest_length), self.stiffness,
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

