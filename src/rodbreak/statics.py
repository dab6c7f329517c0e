"""Quasi-static loading: equilibria of the discrete rod at end distance D and twist Tw, loading paths.

The ends are held as in the experiments, (Hinged("start", twist_angle=0), Hinged("end",
twist_angle=Tw)): end vertices fixed at (0, 0, 0) and (D, 0, 0), the neighbour vertices' z fixed
(end tangents pivot in the x-y plane about z), rotary-stage twist springs on the end edges. An
equilibrium is a zero of exactly the force and torque of kernels.internal_forces (stretch with the
real EA, bend, twist with reference twist, stages), so a dynamics run started from it stays at rest.

Solver: Newton's method with the analytic Hessian of hessian.py (the Jacobian of that force), the
constrained DOFs eliminated, banded LU solves. Full Newton steps run under a watchdog (the energy
may rise for up to WATCHDOG steps, since a long linearised step stretches the stiff edges, but must
then fall below the start); where that fails, monotone Levenberg-Marquardt steps
(H + shift diag|H|) p = -g with an Armijo test on the energy. Frames are time-parallel transported
after every update, before the new state is evaluated. A converged state whose symmetric Hessian is
not positive definite (a saddle, e.g. the straight compressed rod) is left along its softest mode
and solved again. Start: the closed-form elastica at D with a uniform twist density Tw / L, or a
given shape scaled in x to D (a straight one is replaced by the elastica bulge, the imperfection
that leaves the straight state). Twisted shapes leave the plane; nothing assumes planarity.

Residuals are reported dimensionless: max(|force| L^2 / EI, |torque| L / EI) over the free DOFs.

Convergence at the float64 floor. The vertices are absolute coordinates, known to eps |x| ~ eps L
only, and the forces difference them over an edge h = L / N: through the stiff stretch term (the
real EA) that is a force noise of eps N EA L^2 / EI (roundoff_residual, 5e-9 for spaghetti at 50
elements, 2e-7 at 2000), through the fourth-difference bending stencil one of about eps N^3,
which overtakes it at N ~ 700 (4e-6 at 2000: the old solver, which only knew the first, bounced
at that floor for max_iter iterations). A solve therefore converges where the residual is below
tol (raised to ROUNDOFF_MARGIN roundoff_residual), or, failing that, where it is below the floor
of the force sum at the state itself, sum_c |H_rc| eps |q_c| (_roundoff_floor: the force change
when every DOF moves by its rounding) and the Newton correction there is at most STEP_TOL (1e-10
L, 1e-10 rad): the residual left is then the rounding of the coordinates, not a lack of
convergence. For spaghetti at D = 12 to 18 cm and Tw = 0 to 300 deg this takes 2 to 9 Newton
iterations from the elastica start at 400 to 2000 elements (3 to 17 at 50) and 2 to 5 per step
from a loading path's predictor at 50 to 2000 elements (loading_path); about 5 ms per iteration
at 2000 elements.

Loss of stability. Along a loading path a twisted rod can lose its branch (the softest eigenvalue
of the Hessian goes through zero; spaghetti at 355 deg and 50 elements near D = 16.9 cm). The
path then follows the rod as a slow experiment would: from the unstable continuation of the
branch (or where Newton got to), kicked along the unstable mode, damped dynamics until the
kinetic energy has decayed, then Newton (_snap; dynamics.simulate up to SNAP_EXPLICIT_ELEMENTS
elements, the same equations integrated implicitly beyond, where the explicit step ~ h^2 would
make a snap take hours). The path goes on along the branch it snapped to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError, cholesky_banded, eig_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs
from scipy import sparse
from scipy.optimize import brentq
from scipy.sparse.linalg import eigsh

from . import fracture, kernels
from .boundary import Hinged, assemble
from .dynamics import SimulationError, simulate, stable_time_step
from .elastica import solve_end_distance
from .hessian import BANDWIDTH, assemble_hessian, deinterleave, eliminate_dofs, interleave, n_dofs
from .material import Material, ParameterError
from .rod import Rod, check_elements

DEFAULT_ELEMENTS = 50
DEFAULT_TOL = 1e-8           # dimensionless residual, see module docstring
DEFAULT_MAX_ITER = 300       # hard cases (stepping off a lost branch) need a few hundred
STRAIGHT = 1e-9              # a shape deflected less than this times L counts as straight
MAX_SHIFTS = 40              # Levenberg-Marquardt shift increases per Newton iteration
MIN_SHIFT = 1e-6             # first non-zero shift, relative to diag|H|
WATCHDOG = 3                 # full Newton steps allowed before the energy must have dropped
ROUNDOFF_MARGIN = 4.0        # tol is raised to this times the float64 residual floor
STEP_TOL = 1e-10             # Newton correction (positions / L, angles [rad]) of a roundoff-limited solve
CONTINUATION_MAX_ITER = 50   # Newton iterations from a path's predictor before its branch counts as lost
SNAP_KICK = 0.02             # the perturbation that starts a snap, as an amplitude along the unstable mode / L
SNAP_DT = 0.8                # time step of the snap dynamics / dynamics.stable_time_step
SNAP_CHUNK = 500             # Verlet steps between the velocity updates of the artificial damping
SNAP_DAMPING = 1.0           # its rate after the kinetic-energy peak / lowest bending frequency
SNAP_KINETIC = 1e-2          # Newton polishes once the kinetic energy is below this fraction of its peak
SNAP_POLISH_EVERY = 4        # ... every this many chunks
SNAP_POLISH_ITER = 30        # Newton iterations a polish may take
SNAP_PERIODS = 40            # longest snap, in periods of the lowest bending mode
SNAP_EXPLICIT_ELEMENTS = 100 # snaps on meshes up to this size run dynamics.simulate, finer ones implicitly
SNAP_IMPLICIT_DT = 0.05      # largest implicit time step, times 1 / omega_1
SNAP_IMPLICIT_ENERGY = 1e-2  # rise of kinetic plus elastic energy an implicit step may make / kinetic energy
SNAP_IMPLICIT_STEPS = 20000  # most implicit steps (tried ones included) of one snap
MAX_ESCAPES = 3              # restarts from an unstable equilibrium along its softest mode
ESCAPE_POSITION = 0.02       # size of such a restart step / L
ESCAPE_TWIST = 0.5           # or in twist angle [rad]
DIRECT_EIGEN_DOFS = 500      # softest modes of larger Hessians by shift-invert Lanczos (_softest_mode)
ARMIJO = 1e-4                # sufficient-decrease factor of the energy tests
MAX_STEP_POSITION = 0.05     # largest vertex move per iteration / L
MAX_STEP_TWIST = 1.0         # largest twist-angle change per iteration [rad]


class StaticsError(RuntimeError):
    """The equilibrium solver did not converge; the message gives the residual and a remedy."""


# --- validation ---------------------------------------------------------------------------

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


# --- the discrete state and its energy ----------------------------------------------------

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
        return kernels.Geometry(self.x, self.theta, self.d1, self.tangent, self.length, self.kb,
                                self.ref_twist, link_on, rest_length)

    def moved(self, dx: np.ndarray, dtheta: np.ndarray, link_on: np.ndarray,
              rest_length: np.ndarray) -> "_State":
        """A new state moved by dx (M, 3) [m], dtheta (M-1,) [rad], frames time-parallel transported."""
        new = _State(self.x + dx, self.theta + dtheta, self.d1.copy(), self.tangent.copy(),
                     self.length.copy(), self.kb.copy(), self.ref_twist.copy())
        kernels.update_frames(new.geometry(link_on, rest_length))
        return new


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
        """The problem for a rod (its material, rest lengths) under the given boundary conditions."""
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


def _limit_step(step: np.ndarray, length: float) -> np.ndarray:
    """Scale a DOF step (4M-1,) down so no vertex moves more than MAX_STEP_POSITION L, no angle more than MAX_STEP_TWIST."""
    worst = max(np.max(np.abs(step[0::4])), np.max(np.abs(step[1::4])),
                np.max(np.abs(step[2::4]))) / (MAX_STEP_POSITION * length)
    worst = max(worst, np.max(np.abs(step[3::4])) / MAX_STEP_TWIST)
    return step / worst if worst > 1.0 else step


class _BandedLU:
    """LU factors of a banded matrix (2 BANDWIDTH + 1, N) in solve_banded layout, for repeated solves."""

    def __init__(self, band: np.ndarray):
        work = np.empty((3 * BANDWIDTH + 1, band.shape[1]))
        work[BANDWIDTH:] = band
        self.lu, self.pivots, info = dgbtrf(work, BANDWIDTH, BANDWIDTH, overwrite_ab=1)
        self.ok = info == 0

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solution (N,) of the factored system for the right-hand side (N,)."""
        out, _ = dgbtrs(self.lu, BANDWIDTH, BANDWIDTH, rhs, self.pivots)
        return out


@dataclass
class _Point:
    """A state with its energy [J], DOF gradient (4M-1,) and vertex forces (M, 3) [N]."""

    state: _State
    energy: float
    gradient: np.ndarray
    force: np.ndarray

    @classmethod
    def at(cls, problem: "_Problem", state: _State) -> "_Point":
        """Evaluate the problem at a state."""
        return cls(state, *problem.evaluate(state))


def _newton_step(band: np.ndarray, gradient: np.ndarray, shift: float, length: float) -> np.ndarray | None:
    """The step (4M-1,) solving (H + shift diag|H|) p = -g for the band of H, limited in size; None if singular."""
    if shift > 0.0:
        band = band.copy()
        diagonal = np.abs(band[BANDWIDTH])
        band[BANDWIDTH] += shift * np.maximum(diagonal, 1e-12 * np.max(diagonal))
    factors = _BandedLU(band)
    if not factors.ok:
        return None
    step = factors.solve(-gradient)
    if not np.all(np.isfinite(step)):
        return None
    return _limit_step(step, length)


def _move(problem: _Problem, point: _Point, step: np.ndarray) -> _Point:
    """The point reached by a DOF step (4M-1,), frames time-parallel transported."""
    dx = np.empty_like(point.state.x)
    dtheta = np.empty_like(point.state.theta)
    deinterleave(step, dx, dtheta)
    return _Point.at(problem, point.state.moved(dx, dtheta, problem.link_on, problem.rest_length))


def _sufficient_decrease(problem: _Problem, start: _Point, slope: float) -> float:
    """Energy [J] a step of directional derivative slope [J] from start must reach (Armijo, with roundoff slack)."""
    return start.energy + ARMIJO * slope + 1e-12 * (abs(start.energy) + problem.energy_scale)


def _watchdog(problem: _Problem, start: _Point, budget: int,
              band: np.ndarray | None = None) -> tuple[_Point | None, int]:
    """Up to WATCHDOG full Newton steps; the first point with sufficient energy decrease, or None; and the Hessians used.

    Full steps are allowed to raise the energy on the way (a long linearised step stretches the
    stiff edges, which the next step restores), as long as they come back below the start.
    band: the Hessian at start if already evaluated (it counts among the Hessians used).
    """
    point = start
    target = None
    for used in range(1, min(WATCHDOG, budget) + 1):
        if used > 1 or band is None:
            band = problem.hessian(point.state)
        step = _newton_step(band, point.gradient, 0.0, problem.material.length)
        if step is None:
            return None, used
        if target is None:
            slope = float(start.gradient @ step)
            if not slope < 0.0:
                return None, used
            target = _sufficient_decrease(problem, start, slope)
        point = _move(problem, point, step)
        if not math.isfinite(point.energy):
            return None, used
        if point.energy <= target:
            return point, used
    return None, min(WATCHDOG, budget)


def _upper_symmetric(band: np.ndarray) -> np.ndarray:
    """Upper band (BANDWIDTH + 1, N) of the symmetric part (H + H^T) / 2 of a (2 BANDWIDTH + 1, N) band."""
    n = band.shape[1]
    upper = np.zeros((BANDWIDTH + 1, n))
    for k in range(BANDWIDTH + 1):
        upper[BANDWIDTH - k, k:] = 0.5 * (band[BANDWIDTH - k, k:] + band[BANDWIDTH + k, :n - k])
    return upper


def _is_positive_definite(upper: np.ndarray) -> bool:
    """True if a symmetric band (upper layout) is positive definite (banded Cholesky succeeds)."""
    try:
        cholesky_banded(upper, lower=False, check_finite=False)
    except LinAlgError:
        return False
    return True


def _damped_step(problem: _Problem, start: _Point, shift: float,
                 band: np.ndarray | None = None) -> tuple[_Point, float]:
    """A monotone Levenberg-Marquardt step: the shift (relative to diag|H|) raised tenfold until the
    step is a descent direction that passes the Armijo energy test; (point, shift used).
    band: the Hessian at start if already evaluated."""
    if band is None:
        band = problem.hessian(start.state)
    shift = max(shift, MIN_SHIFT)
    for _ in range(MAX_SHIFTS):
        step = _newton_step(band, start.gradient, shift, problem.material.length)
        if step is not None:
            slope = float(start.gradient @ step)
            if slope < 0.0:
                trial = _move(problem, start, step)
                if (math.isfinite(trial.energy)
                        and trial.energy <= _sufficient_decrease(problem, start, slope)):
                    return trial, shift
        shift *= 10.0
    raise StaticsError(
        f"equilibrium search stalled at residual {problem.residual(start.gradient):.3g} (no "
        f"energy-decreasing step even with a shift of {shift:.3g}); start from a nearer shape")


def _roundoff_floor(problem: _Problem, band: np.ndarray, state: _State) -> float:
    """The dimensionless residual float64 can guarantee at this state: max over the free DOFs of
    sum_c |H_rc| eps |q_c| / scale_r, the force change when every DOF q_c moves by its rounding
    error eps |q_c| (the edges are differences of absolute coordinates, so a vertex is only known
    to about eps L; through the stretch term this is eps EA L / h, through the fourth-difference
    bending stencil eps EI L / h^3, i.e. eps N EA L^2 / EI and eps N^3 in units of EI / L^2)."""
    n = band.shape[1]
    dofs = np.empty(n)
    interleave(state.x, state.theta, dofs)
    rounding = np.finfo(float).eps * np.abs(dofs)
    floor = np.zeros(n)
    for k in range(-BANDWIDTH, BANDWIDTH + 1):
        lo, hi = max(0, -k), min(n, n - k)          # H[c + k, c] = band[BANDWIDTH + k, c]
        floor[lo + k:hi + k] += np.abs(band[BANDWIDTH + k, lo:hi]) * rounding[lo:hi]
    floor[problem.fixed] = 0.0
    return float(np.max(floor / problem.dof_scale))


def _step_size(problem: _Problem, step: np.ndarray | None) -> float:
    """Largest entry of a DOF step (4M-1,) in natural units (positions / L, angles in rad); inf for None."""
    return math.inf if step is None else float(np.max(np.abs(step) / problem.dof_length))


def _newton(problem: _Problem, state: _State, tol: float, max_iter: int) -> tuple[_Point, int, float, float]:
    """Safeguarded Newton iteration to a zero of the gradient; (point, Hessian evaluations, residual,
    the residual bound it was accepted under).

    With no shift, full Newton steps under a watchdog (_watchdog); where they fail, monotone
    Levenberg-Marquardt steps (H + shift diag|H|) p = -g with an Armijo energy test, the shift
    raised tenfold on failure and lowered tenfold on success, back to plain Newton.

    Converged: residual <= tol, or, where tol lies below what float64 allows (fine meshes), the
    residual is within the roundoff floor of the force sum (_roundoff_floor) and the Newton
    correction there is at most STEP_TOL (positions / L, angles in rad): then the remaining
    residual is the force of the rounding of the coordinates; that last correction is applied.
    A StaticsError carries the last (lowest-energy) point reached as its attribute `point`.
    """
    point = _Point.at(problem, state)
    residual = problem.residual(point.gradient)
    if not math.isfinite(residual):
        raise StaticsError("the initial shape has non-finite forces: give a different initial shape")
    shift = 0.0
    iterations = 0
    length = problem.material.length
    while residual > tol:
        if iterations >= max_iter:
            error = StaticsError(
                f"equilibrium not converged after max_iter = {max_iter} Newton iterations: residual "
                f"{residual:.3g} > tol = {tol:.3g}; raise max_iter, loosen tol or start from a nearer shape")
            error.point = point
            raise error
        band = problem.hessian(point.state)
        floor = _roundoff_floor(problem, band, point.state)
        if residual <= floor:
            step = _newton_step(band, point.gradient, 0.0, length)
            if _step_size(problem, step) <= STEP_TOL:
                iterations += 1
                polished = _move(problem, point, step)
                if problem.residual(polished.gradient) <= floor:
                    point = polished
                return point, iterations, problem.residual(point.gradient), floor
        if shift == 0.0:
            found, used = _watchdog(problem, point, max_iter - iterations, band)
            iterations += used
            if found is not None:
                point = found
                residual = problem.residual(point.gradient)
                continue
            shift = MIN_SHIFT
            if iterations >= max_iter:
                continue
        # (a failed watchdog leaves the point where it was: band is still its Hessian)
        try:
            point, shift = _damped_step(problem, point, shift, band)
        except StaticsError as error:
            error.point = point
            raise
        iterations += 1
        residual = problem.residual(point.gradient)
        shift = 0.0 if shift <= MIN_SHIFT else 0.1 * shift
    return point, iterations, residual, tol


def _symmetric_band(problem: _Problem, point: _Point) -> np.ndarray:
    """Upper band (BANDWIDTH + 1, 4M-1) of the symmetric part of the Hessian in units of EI / L,
    positions measured in L; fixed DOFs get the largest diagonal entry (they cannot move)."""
    upper = _upper_symmetric(problem.hessian(point.state))
    n = upper.shape[1]
    scale = problem.dof_length
    for k in range(BANDWIDTH + 1):
        upper[BANDWIDTH - k, k:] *= scale[:n - k] * scale[k:] / problem.energy_scale
    upper[BANDWIDTH, problem.fixed] = np.max(np.abs(upper[BANDWIDTH]))
    return upper


def _softest_mode(upper: np.ndarray) -> np.ndarray:
    """Unit eigenvector (N,) of the lowest eigenvalue of a symmetric band (upper layout).

    Small bands: LAPACK's banded eigensolver. Beyond DIRECT_EIGEN_DOFS it costs O(N^2) (seconds
    on fine meshes), so there: shift-invert Lanczos (ARPACK, sparse LU) for the few eigenvalues
    nearest a shift sigma (first just below 0, where the soft modes are); the lowest of them is
    the lowest of all once the band minus (that value - tiny) is positive definite, else sigma is
    moved below it and the search repeated."""
    n = upper.shape[1]
    if n <= DIRECT_EIGEN_DOFS:
        _, vectors = eig_banded(upper, lower=False, select="i", select_range=(0, 0), check_finite=False)
        return vectors[:, 0]
    offsets = list(range(BANDWIDTH + 1))
    diagonals = [upper[BANDWIDTH - k, k:] for k in offsets]
    matrix = sparse.diags(diagonals + diagonals[1:], offsets + [-k for k in offsets[1:]], format="csc")
    sigma = -1e-6
    for _ in range(20):
        values, vectors = eigsh(matrix, k=6, sigma=sigma, which="LM", ncv=40, v0=np.ones(n))
        lowest = int(np.argmin(values))
        value = float(values[lowest])
        shifted = upper.copy()
        shifted[BANDWIDTH] -= value - 1e-9 * max(1e-3, abs(value))
        if _is_positive_definite(shifted):
            return vectors[:, lowest]
        sigma = 2.0 * min(sigma, value) - 1e-3
    raise StaticsError("the softest mode of the Hessian could not be found")


def _escape_step(problem: _Problem, point: _Point, upper: np.ndarray) -> np.ndarray:
    """A DOF step (4M-1,) along the softest mode, sized to ESCAPE_POSITION L (or ESCAPE_TWIST rad), signed downhill."""
    mode = _softest_mode(upper) * problem.dof_length
    mode[problem.fixed] = 0.0
    positions = np.max(np.abs(np.delete(mode, np.s_[3::4])))
    angles = np.max(np.abs(mode[3::4]))
    size = min(ESCAPE_POSITION * problem.material.length / positions if positions > 0 else np.inf,
               ESCAPE_TWIST / angles if angles > 0 else np.inf)
    step = size * mode
    down = [_move(problem, point, sign * step) for sign in (1.0, -1.0)]
    return step if down[0].energy <= down[1].energy else -step


def _stable_equilibrium(problem: _Problem, state: _State, tol: float, max_iter: int,
                        escapes: int = MAX_ESCAPES) -> tuple[_Point, int, float, bool, float]:
    """Newton to an equilibrium; if it is unstable (a saddle such as the straight compressed rod),
    step off along the softest mode and solve again, up to `escapes` times.
    (point, iterations, residual, stable, residual bound accepted under). A StaticsError after
    a restart carries the unstable equilibrium stepped off as its attribute `saddle`."""
    iterations = 0
    saddle = None
    for escape in range(escapes + 1):
        try:
            point, used, residual, bound = _newton(problem, state, tol, max_iter - iterations)
        except StaticsError as error:
            if escape == 0:
                raise
            wrapped = StaticsError(
                f"{error} (after stepping off an unstable equilibrium: past a loss of stability the "
                "stable state may be far away, e.g. the rod snaps)")
            wrapped.point = getattr(error, "point", None)
            wrapped.saddle = saddle
            raise wrapped from None
        iterations += used
        upper = _symmetric_band(problem, point)
        stable = _is_positive_definite(upper)
        if stable or escape == escapes:
            return point, iterations, residual, stable, bound
        saddle = point
        dx = np.empty_like(point.state.x)
        dtheta = np.empty_like(point.state.theta)
        deinterleave(_escape_step(problem, point, upper), dx, dtheta)
        state = point.state.moved(dx, dtheta, problem.link_on, problem.rest_length)
    raise AssertionError("unreachable")


# --- initial shapes -----------------------------------------------------------------------

def _uniform_twist(rod: Rod, twist: float) -> np.ndarray:
    """Twist angles (M-1,) [rad] giving the uniform density Tw / L against the rod's frames and stages."""
    bc = assemble(rod, boundary_conditions(twist))
    density = twist / rod.material.length
    h = rod.rest_lengths
    theta = np.empty(rod.n_links)
    offset = kernels.stage_offset(bc.stage_axis[0], rod.d1, rod.tangents, 0)
    theta[0] = 0.5 * density * h[0] - offset
    for j in range(1, rod.n_links):
        theta[j] = theta[j - 1] + 0.5 * density * (h[j - 1] + h[j]) - rod.reference_twist[j]
    return theta


def _elastica_rod(material: Material, end_distance: float, twist: float, n_elements: int) -> Rod:
    """The discrete rod on the closed-form planar elastica at end distance D, twist spread uniformly."""
    length = material.length
    s = np.linspace(0.0, length, n_elements + 1)
    x, y, _, _ = solve_end_distance(end_distance, length).shape(s)
    positions = np.stack([x, y, np.zeros_like(s)], axis=1)
    positions[0] = 0.0
    positions[-1] = (end_distance, 0.0, 0.0)
    rod = Rod.from_centerline(material, positions)
    rod.twist[:] = _uniform_twist(rod, twist)
    return rod


def _rod_from_initial(material: Material, end_distance: float, twist: float,
                      initial) -> Rod:
    """A copy of the initial rod (or Equilibrium's rod) with x scaled to the end distance, hinges imposed."""
    old_twist = None
    if isinstance(initial, Equilibrium):
        old_twist = initial.twist
        initial = initial.rod
    if not isinstance(initial, Rod):
        raise ParameterError(f"initial must be a Rod, an Equilibrium or None, got {type(initial).__name__}")
    if not np.all(initial.link_on):
        raise ParameterError("initial must be an intact rod (no fracture gaps)")
    n_links = initial.n_links
    positions = initial.positions - initial.positions[0]
    span = positions[-1, 0]
    if not span > 0.0:
        raise ParameterError("initial must run along +x (its last vertex at larger x than its first)")
    positions[:, 0] *= end_distance / span
    positions[0] = 0.0
    positions[-1] = (end_distance, 0.0, 0.0)
    positions[1, 2] = positions[-2, 2] = 0.0
    if np.max(np.abs(positions[:, 1:])) < STRAIGHT * material.length:
        # seed the imperfection that leaves the straight state: the elastica bulge to +y
        s = np.linspace(0.0, material.length, n_links + 1)
        x, y, _, _ = solve_end_distance(end_distance, material.length).shape(s)
        positions = np.stack([x, y, np.zeros_like(s)], axis=1)
        positions[0] = 0.0
        positions[-1] = (end_distance, 0.0, 0.0)
    rod = Rod(material=material, positions=initial.positions.copy(),
              velocities=np.zeros_like(positions), twist=initial.twist.copy(),
              twist_rate=np.zeros(n_links), d1=initial.d1.copy(), tangents=initial.tangents.copy(),
              link_on=np.ones(n_links, dtype=np.bool_),
              rest_lengths=np.full(n_links, material.length / n_links),
              reference_twist=initial.reference_twist.copy(),
              frozen_vertex=np.zeros(n_links + 1, dtype=np.bool_),
              frozen_link=np.zeros(n_links, dtype=np.bool_))
    rod.update_frames()
    rod.positions[:] = positions
    rod.update_frames()                    # frames transported from the initial shape
    if old_twist is not None and twist != old_twist:
        rod.twist += (twist - old_twist) * (np.arange(n_links) + 0.5) / n_links
    return rod


# --- results ------------------------------------------------------------------------------

@dataclass
class Equilibrium:
    """An equilibrium of the discrete rod at end distance D [m] and twist Tw [rad], SI units.

    rod: the Rod in equilibrium (start dynamics from it with `boundary`); arc_length, curvature
    [1/m], twist_density [rad/m], stress [Pa] per vertex (M,); positions (M, 3) [m]; peak_stress
    [Pa] and its vertex peak_index; kappa_max [1/m]; energy [J] (stretch + bend + twist + stages);
    end_force [N] compressive load along x (reaction at the end vertices); end_torque [N m] twisting
    moment of the stages (GJ times the end twist density); iterations, residual (dimensionless,
    see module docstring), stable (the symmetric part of the constrained Hessian is positive
    definite; the solver steps off saddles, so False only where no stable state was found),
    converged (always True: unconverged solves raise StaticsError), tolerance (the residual bound
    the solve was accepted under: tol raised to the float64 floor, see _newton; residual <= it),
    snapped (True where a loading path lost its branch and the state came from following the
    snap with damped dynamics, see loading_path).
    """

    rod: Rod
    boundary: tuple
    end_distance: float
    twist: float
    criterion: str
    arc_length: np.ndarray
    positions: np.ndarray
    curvature: np.ndarray
    twist_density: np.ndarray
    stress: np.ndarray
    peak_stress: float
    peak_index: int
    kappa_max: float
    energy: float
    end_force: float
    end_torque: float
    iterations: int
    residual: float
    stable: bool = True
    converged: bool = True
    tolerance: float = math.nan
    snapped: bool = False

    def stress_profile(self, criterion: str = "paper") -> np.ndarray:
        """Effective stress per vertex (M,) [Pa] under another criterion."""
        return fracture.stress_profile(self.curvature, self.twist_density, self.rod.material,
                                       criterion)

    @property
    def out_of_plane(self) -> float:
        """Largest |z| of the centre line [m] (zero for a planar shape)."""
        return float(np.max(np.abs(self.positions[:, 2])))


def _result(rod: Rod, problem: _Problem, boundary: tuple, end_distance: float, twist: float,
            criterion: str, iterations: int, residual: float, energy: float,
            force: np.ndarray, stable: bool, tolerance: float = math.nan) -> Equilibrium:
    """Collect the measures of a converged rod into an Equilibrium."""
    curvature, density = problem.measures(rod)
    stress = fracture.stress_profile(curvature, density, rod.material, criterion)
    peak = int(np.argmax(stress))
    return Equilibrium(
        rod=rod, boundary=boundary, end_distance=end_distance, twist=twist, criterion=criterion,
        arc_length=rod.arc_length, positions=rod.positions.copy(), curvature=curvature,
        twist_density=density, stress=stress, peak_stress=float(stress[peak]), peak_index=peak,
        kappa_max=float(np.max(curvature)), energy=energy,
        end_force=float(0.5 * (force[-1, 0] - force[0, 0])),
        end_torque=float(rod.material.twist_stiffness * 0.5 * (density[0] + density[-1])),
        iterations=iterations, residual=residual, stable=stable, tolerance=tolerance)


# --- public API ---------------------------------------------------------------------------

def equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                n_elements: int | None = None, initial=None, tol: float = DEFAULT_TOL,
                max_iter: int = DEFAULT_MAX_ITER, criterion: str = "paper") -> Equilibrium:
    """Equilibrium at end distance D [m] (0 < D < L) and twist Tw [rad] between hinged rotary stages.

    n_elements defaults to 50 (or the initial's); initial (Rod or Equilibrium) is scaled in x to D,
    otherwise the closed-form elastica with uniform twist is the start; tol is the dimensionless
    residual (module docstring), raised to ROUNDOFF_MARGIN times roundoff_residual (the float64
    floor of the stiff stretch forces) where smaller; on fine meshes, where the bending forces'
    rounding floor is above even that, a solve also converges at that floor once the Newton
    correction is below STEP_TOL (see _newton; Equilibrium.tolerance says which bound held).
    Where Newton converges to an unstable equilibrium and cannot find a stable one from it, the
    snap from it is followed with damped dynamics (_snap; the result has snapped=True). Raises
    StaticsError if Newton does not converge in max_iter iterations (Hessian evaluations).
    """
    length = material.length
    end_distance = check_end_distance(end_distance, length)
    twist = check_twist(twist)
    fracture.criterion_code(criterion)
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise ParameterError(f"tol must be > 0 (dimensionless residual), got {tol!r}")
    if int(max_iter) != max_iter or max_iter < 0:
        raise ParameterError(f"max_iter must be an integer >= 0, got {max_iter!r}")
    if initial is None:
        n = DEFAULT_ELEMENTS if n_elements is None else check_elements(n_elements)
        rod = _elastica_rod(material, end_distance, twist, n)
    else:
        rod = _rod_from_initial(material, end_distance, twist, initial)
        if n_elements is not None and check_elements(n_elements) != rod.n_links:
            raise ParameterError(f"n_elements must match the initial shape's {rod.n_links} elements, "
                                 f"got {n_elements!r}")
    try:
        return _solve(rod, end_distance, twist, tol, int(max_iter), criterion)
    except StaticsError as error:
        saddle = getattr(error, "saddle_rod", None)
        if saddle is None:
            raise
        try:   # Newton lost its way from the saddle: follow the snap as loading_path does
            return _snap(material, twist, end_distance, saddle,
                         dict(tol=tol, max_iter=int(max_iter), criterion=criterion))
        except StaticsError:
            raise error from None


def _solve(rod: Rod, end_distance: float, twist: float, tol: float, max_iter: int, criterion: str,
           escapes: int = MAX_ESCAPES) -> Equilibrium:
    """Newton from the rod's shape (ends already at 0 and D) to the Equilibrium (the rod is changed
    in place); escapes: restarts allowed from unstable equilibria. On StaticsError the rod holds
    the last state Newton reached, and error.saddle_rod (or None) the unstable equilibrium last
    stepped off."""
    boundary = boundary_conditions(twist)
    problem = _Problem.build(rod, boundary)
    tol = max(tol, ROUNDOFF_MARGIN * problem.roundoff)
    try:
        point, iterations, residual, stable, bound = _stable_equilibrium(
            problem, _State.of_rod(rod), tol, max_iter, escapes)
    except StaticsError as error:
        reached = getattr(error, "point", None)
        if reached is not None:
            _store(rod, reached.state)
        saddle = getattr(error, "saddle", None)
        if saddle is not None:
            error.saddle_rod = rod.copy()
            _store(error.saddle_rod, saddle.state)
        raise
    _store(rod, point.state)
    return _result(rod, problem, boundary, end_distance, twist, criterion, iterations, residual,
                   point.energy, point.force, stable, bound)


def _store(rod: Rod, state: _State) -> None:
    """Write a solver state into the rod (positions, twist, frames), velocities untouched."""
    rod.positions[:] = state.x
    rod.twist[:] = state.theta
    rod.d1[:] = state.d1
    rod.tangents[:] = state.tangent
    rod.reference_twist[:] = state.ref_twist
    rod.update_frames()


def relaxed(eq: Equilibrium, displacement: np.ndarray, tol: float = DEFAULT_TOL,
            max_iter: int = DEFAULT_MAX_ITER) -> Equilibrium:
    """The equilibrium reached from eq's shape moved by displacement (M, 3) [m] (end vertices
    and their neighbours held), at the same end distance and twist: a naturally straight rod relaxes back to an
    equilibrium, which is eq's own unless the displacement takes it to another branch."""
    rod = eq.rod.copy()
    if displacement.shape != rod.positions.shape:
        raise ParameterError(f"displacement must have shape {rod.positions.shape}, got {displacement.shape}")
    rod.positions[2:-2] += displacement[2:-2]
    rod.velocities[:] = 0.0
    rod.twist_rate[:] = 0.0
    rod.update_frames()
    return _solve(rod, eq.end_distance, eq.twist, tol, int(max_iter), eq.criterion)


def loaded_equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                       n_elements: int | None = None, criterion: str = "paper",
                       n_steps: int = 16) -> Equilibrium:
    """The equilibrium an experiment reaches at end distance D [m]: twisted by Tw [rad] nearly
    straight, then bent in n_steps of continuation (a twisted rod can hold two stable shapes at
    one D, and the loading history picks one); where the branch is lost on the way, the state the
    rod snaps to, followed with damped dynamics (loading_path, _snap), and the path continued on
    the new branch to D (if even that fails, the state solved afresh at D). At zero twist the
    elastica start is on the branch already."""
    d = check_end_distance(end_distance, material.length)
    twist = check_twist(twist)
    if twist == 0.0 or d >= 0.999 * material.length:
        return equilibrium(material, d, twist, n_elements=n_elements, criterion=criterion)
    try:
        path = loading_path(material, twist, end_distances=n_steps, d_min=d,
                            n_elements=n_elements, criterion=criterion)
        return path.equilibria[-1]
    except StaticsError:
        return equilibrium(material, d, twist, n_elements=n_elements, criterion=criterion)


def critical_curvature_at(material: Material, end_distance: float, twist: float = 0.0,
                          n_elements: int | None = None) -> float:
    """kappa_max [1/m] of the loaded equilibrium at end distance D [m] and twist Tw [rad] (maps a measured D at fracture to kappa_c)."""
    return loaded_equilibrium(material, end_distance, twist, n_elements=n_elements).kappa_max


def end_distance_derivative(eq: Equilibrium) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives along the equilibrium branch: d positions / dD (M, 3) [m/m] and d twist / dD (M-1,) [rad/m].

    From the Hessian: H_ff dq_f = -H_f,x_end with the end vertex moved by dD (exact to first order;
    the twist angles against frames carried by time-parallel transport).
    """
    problem = _Problem.build(eq.rod, eq.boundary)
    state = _State.of_rod(eq.rod)
    n = n_dofs(state.x.shape[0])
    full = np.empty((2 * BANDWIDTH + 1, n))
    assemble_hessian(state.geometry(problem.link_on, problem.rest_length), problem.stiffness,
                     problem.stages.stage_link, full)
    end_x = 4 * (state.x.shape[0] - 1)
    column = np.zeros(n)
    rows = np.arange(max(0, end_x - BANDWIDTH), end_x + 1)
    column[rows] = full[BANDWIDTH + rows - end_x, end_x]
    rhs = -column
    rhs[problem.fixed] = 0.0
    factors = _BandedLU(problem.hessian(state))
    if not factors.ok:
        raise StaticsError("the Hessian of this equilibrium is singular (a bifurcation point): "
                           "its derivative along D is not defined")
    dq = factors.solve(rhs)
    dq[end_x] = 1.0
    dx = np.empty_like(state.x)
    dtheta = np.empty_like(state.theta)
    deinterleave(dq, dx, dtheta)
    return dx, dtheta


@dataclass
class LoadingPath:
    """A quasi-static loading path at fixed twist [rad]: per step (K,) arrays end_distance [m],
    kappa_max [1/m], peak_stress [Pa], energy [J], end_force [N], end_torque [N m], iterations,
    and the equilibria. With stop_at_stress [Pa] the last step is the refined fracture point
    (fracture, its end distance fracture_end_distance [m]); None if the stress was not reached."""

    twist: float
    criterion: str
    stop_at_stress: float | None
    equilibria: list = field(repr=False)
    fracture: Equilibrium | None = field(default=None, repr=False)

    def _values(self, name: str) -> np.ndarray:
        """One attribute of every step (K,)."""
        return np.array([getattr(eq, name) for eq in self.equilibria], dtype=float)

    @property
    def end_distance(self) -> np.ndarray:
        """End distances (K,) [m]."""
        return self._values("end_distance")

    @property
    def kappa_max(self) -> np.ndarray:
        """Maximum curvature (K,) [1/m]."""
        return self._values("kappa_max")

    @property
    def peak_stress(self) -> np.ndarray:
        """Peak effective stress (K,) [Pa]."""
        return self._values("peak_stress")

    @property
    def energy(self) -> np.ndarray:
        """Elastic energy (K,) [J]."""
        return self._values("energy")

    @property
    def end_force(self) -> np.ndarray:
        """Compressive end load (K,) [N]."""
        return self._values("end_force")

    @property
    def end_torque(self) -> np.ndarray:
        """Stage twisting moment (K,) [N m]."""
        return self._values("end_torque")

    @property
    def positions(self) -> np.ndarray:
        """Centre lines of all steps (K, M, 3) [m]."""
        return np.array([eq.positions for eq in self.equilibria])

    @property
    def iterations(self) -> np.ndarray:
        """Newton iterations per step (K,)."""
        return self._values("iterations").astype(int)

    @property
    def fracture_end_distance(self) -> float | None:
        """End distance [m] where the peak stress equals stop_at_stress, or None."""
        return None if self.fracture is None else self.fracture.end_distance


def default_end_distances(length: float, n_steps: int, d_min: float) -> np.ndarray:
    """n_steps end distances (K,) [m] from 0.999 L down to d_min, evenly spaced in sqrt(1 - D/L) (about evenly in curvature)."""
    top, bottom = math.sqrt(1e-3), math.sqrt(1.0 - d_min / length)
    if bottom <= top:
        raise ParameterError(f"d_min must be in (0, {0.999 * length:g} m), got {d_min!r}")
    root_gap = np.linspace(top, bottom, n_steps)
    return length * (1.0 - root_gap ** 2)


def loading_path(material: Material, twist: float = 0.0, end_distances=None,
                 d_min: float | None = None, n_elements: int | None = None,
                 stop_at_stress: float | None = None, criterion: str = "paper",
                 tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER) -> LoadingPath:
    """Continuation in D from near-straight (0.999 L) down to d_min (default 0.2 L) at twist Tw [rad].

    end_distances: decreasing array [m], or a number of steps (default 32, spaced evenly in
    sqrt(1 - D/L)). Each step starts from a predictor (_predictor: linear in s = sqrt(1 - D/L)
    through the last two steps of the branch, or along the branch tangent), scaled in x to the
    new D, and Newton follows the branch in a few iterations (2 to 5 for spaghetti at 50 to 2000
    elements; more than CONTINUATION_MAX_ITER counts as lost). Where the branch is lost (Newton
    fails, or ends on an equilibrium whose Hessian is not positive definite, as a twisted rod
    loses stability), the rod snaps as in a slow experiment: damped dynamics from there to the
    next stable state, polished by Newton (_snap); that step has snapped=True and the path goes
    on along the new branch. With stop_at_stress [Pa] the path stops where the peak stress first
    reaches it, and D is refined by brentq to the point of equality, which becomes the last step
    (where the stress is first reached in a snap, the snapped state is the last step instead).
    """
    length = material.length
    twist = check_twist(twist)
    fracture.criterion_code(criterion)
    if stop_at_stress is not None:
        stop_at_stress = float(stop_at_stress)
        if not (math.isfinite(stop_at_stress) and stop_at_stress > 0.0):
            raise ParameterError(f"stop_at_stress must be > 0 Pa, got {stop_at_stress!r}")
        check_twist_below_yield(material, twist, stop_at_stress, criterion)
    d_min = 0.2 * length if d_min is None else float(d_min)
    if not (math.isfinite(d_min) and 0.0 < d_min < 0.999 * length):
        raise ParameterError(f"d_min must be in (0, 0.999 L = {0.999 * length:g} m), got {d_min!r}")
    if end_distances is None or np.ndim(end_distances) == 0:
        n_steps = 32 if end_distances is None else end_distances
        if int(n_steps) != n_steps or n_steps < 1:
            raise ParameterError(f"end_distances as a number of steps must be an integer >= 1, got {n_steps!r}")
        distances = default_end_distances(length, int(n_steps), d_min)
    else:
        distances = np.asarray(end_distances, dtype=float).ravel()
        for d in distances:
            check_end_distance(d, length)
        if distances.size == 0 or np.any(np.diff(distances) >= 0.0):
            raise ParameterError("end_distances must be a non-empty, strictly decreasing sequence in (0, L)")
    solve = dict(tol=tol, max_iter=max_iter, criterion=criterion)
    steps: list[Equilibrium] = []
    previous = None
    for d in distances:
        if previous is None:
            eq = equilibrium(material, d, twist, n_elements=n_elements, **solve)
        else:
            eq = _next_step(material, twist, steps, d, solve)
        if stop_at_stress is not None and eq.peak_stress >= stop_at_stress:
            if previous is None:
                raise ParameterError(
                    f"sigma_c must be > {eq.peak_stress:.4g} Pa, the peak stress of the barely bent rod "
                    f"(D = {eq.end_distance:.6g} m, twist {twist:.4g} rad), or the rod breaks before it is "
                    f"bent; got {stop_at_stress:.4g} Pa")
            if eq.snapped:
                # sigma reached in the snap: the rod breaks as it loses stability (between the
                # last two steps); no root to refine across the jump, the snapped state stands
                found = eq
            else:
                found = _refine_fracture(material, twist, stop_at_stress, eq, previous,
                                         n_elements, solve)
            steps.append(found)
            return LoadingPath(twist, criterion, stop_at_stress, steps, found)
        steps.append(eq)
        previous = eq
    return LoadingPath(twist, criterion, stop_at_stress, steps, None)


def _gap(end_distance: float, length: float) -> float:
    """s = sqrt(1 - D / L), the path parameter: the buckling amplitude grows about linearly in it."""
    return math.sqrt(max(0.0, 1.0 - end_distance / length))


def _predictor(steps: list, end_distance: float) -> Rod:
    """Continuation predictor at end_distance [m] from the path so far (positions and twist angles):
    linear in s = sqrt(1 - D / L) through the last two steps on the current branch, or along the
    tangent (end_distance_derivative) from the last step alone (first step, or just after a snap)."""
    last = steps[-1]
    length = last.rod.material.length
    s_last, s_new = _gap(last.end_distance, length), _gap(end_distance, length)
    rod = last.rod.copy()
    if len(steps) >= 2 and not last.snapped:
        older = steps[-2]
        s_old = _gap(older.end_distance, length)
        if s_last != s_old:
            f = (s_new - s_last) / (s_last - s_old)
            rod.positions += f * (last.rod.positions - older.rod.positions)
            rod.twist += f * (last.rod.twist - older.rod.twist)
            return rod
    try:
        dx, dtheta = end_distance_derivative(last)
    except StaticsError:
        return rod
    # dD/ds = -2 L s: a step linear in s, not in D (near straight the amplitude goes as sqrt(L - D))
    delta = -2.0 * length * s_last * (s_new - s_last) if s_last > 0.0 else end_distance - last.end_distance
    rod.positions += delta * dx
    rod.twist += delta * dtheta
    return rod


def _next_step(material: Material, twist: float, steps: list, end_distance: float,
               solve: dict) -> Equilibrium:
    """The path's equilibrium at end_distance [m] after its last step: Newton from the continuation
    predictor (at most CONTINUATION_MAX_ITER iterations, no restarts); where that fails or ends on
    an unstable equilibrium, the branch is lost and the rod snaps (_snap)."""
    start = _rod_from_initial(material, end_distance, twist, _predictor(steps, end_distance))
    max_iter = min(int(solve["max_iter"]), CONTINUATION_MAX_ITER)
    try:
        eq = _solve(start, end_distance, twist, solve["tol"], max_iter, solve["criterion"], escapes=0)
    except StaticsError:
        return _snap(material, twist, end_distance, start, solve)   # start: where Newton got to
    if eq.stable:
        return eq
    return _snap(material, twist, end_distance, eq.rod, solve)


def _unstable_mode(problem: _Problem, point: _Point) -> np.ndarray | None:
    """The softest mode of the symmetric Hessian as a DOF vector (4M-1,) [m, rad] with its largest
    vertex displacement 1 m, signed downhill; None where the Hessian is positive definite."""
    upper = _symmetric_band(problem, point)
    if _is_positive_definite(upper):
        return None
    step = _escape_step(problem, point, upper)
    positions = np.max(np.abs(np.delete(step, np.s_[3::4])))
    return step / positions if positions > 0.0 else None


def _kick(problem: _Problem, point: _Point, rod: Rod) -> None:
    """Set the rod's velocities (in place) to grow along the unstable mode from an amplitude of
    SNAP_KICK L at its own rate sigma (H phi = -sigma^2 M phi along it, at least 0.1 times the lowest
    bending frequency): the small perturbation that starts a slow experiment's snap."""
    mode = _unstable_mode(problem, point)
    if mode is None:
        return
    dx = np.empty_like(rod.positions)
    dtheta = np.empty_like(rod.twist)
    deinterleave(mode, dx, dtheta)
    band = _upper_symmetric(problem.hessian(point.state))
    curvature = float(mode @ _symmetric_product(band, mode))       # phi^T H phi [N m]
    inertia = float(np.sum(rod.vertex_mass[:, None] * dx ** 2) + np.sum(rod.link_inertia * dtheta ** 2))
    rate = max(math.sqrt(max(-curvature, 0.0) / inertia),
               0.1 * problem.material.bending_mode_frequency(1))
    speed = SNAP_KICK * problem.material.length * rate
    rod.velocities[:] = speed * dx
    rod.twist_rate[:] = speed * dtheta


def _symmetric_product(upper: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """A symmetric band matrix in upper layout (BANDWIDTH + 1, N) times a vector (N,)."""
    n = vector.size
    out = upper[BANDWIDTH] * vector
    for k in range(1, BANDWIDTH + 1):
        row = upper[BANDWIDTH - k, k:]          # entries (c - k, c)
        out[:n - k] += row * vector[k:]
        out[k:] += row * vector[:n - k]
    return out


def _snap(material: Material, twist: float, end_distance: float, rod: Rod, solve: dict) -> Equilibrium:
    """The stable state the rod snaps to at end_distance [m] from where its branch was lost (rod:
    the unstable equilibrium the branch continues into, or the state Newton reached), as a slow
    experiment finds it. Kicked along the unstable mode (_kick), the rod moves under its own
    dynamics with the hinged stages at Tw until the kinetic energy has passed its peak; from then
    on an artificial viscous damping of SNAP_DAMPING times the lowest bending frequency omega_1
    is added; once the kinetic energy is below SNAP_KINETIC of its peak, Newton polishes the state
    (no restarts), accepted where it converges to a stable equilibrium. The dynamics is
    dynamics.simulate (velocities scaled down every SNAP_CHUNK steps for the damping) up to
    SNAP_EXPLICIT_ELEMENTS elements; on finer meshes, where the explicit step (~h^2) would make a
    snap cost hours, the same equations of motion integrated implicitly (_implicit_motion).
    StaticsError if no stable state is found within SNAP_PERIODS periods 2 pi / omega_1."""
    boundary = boundary_conditions(twist)
    problem = _Problem.build(rod, boundary)
    rod = rod.copy()
    rod.velocities[:] = 0.0
    rod.twist_rate[:] = 0.0
    _kick(problem, _Point.at(problem, _State.of_rod(rod)), rod)
    motion = _explicit_motion if rod.n_links <= SNAP_EXPLICIT_ELEMENTS else _implicit_motion
    polishes = 0
    for state in motion(problem, rod, boundary):
        polishes += 1
        if polishes % SNAP_POLISH_EVERY != 1:
            continue
        trial = state.copy()
        trial.velocities[:] = 0.0
        trial.twist_rate[:] = 0.0
        try:
            eq = _solve(trial, end_distance, twist, solve["tol"], SNAP_POLISH_ITER,
                        solve["criterion"], escapes=0)
        except StaticsError:
            continue
        if eq.stable:
            eq.snapped = True
            return eq
    raise StaticsError(
        f"no stable state found after the loss of stability at end_distance = {end_distance:g} m "
        f"(twist {twist:g} rad): the damped dynamics did not settle within {SNAP_PERIODS} periods "
        "of the lowest bending mode")


class _Settling:
    """Kinetic-energy bookkeeping of a snap: undamped until the kinetic energy has passed its peak
    (fallen below half of it), then damped; settled once below SNAP_KINETIC of the peak."""

    def __init__(self):
        self.peak = 0.0
        self.damped = False

    def update(self, kinetic: float) -> bool:
        """Record the kinetic energy [J]; True once the motion has settled enough to polish."""
        self.peak = max(self.peak, kinetic)
        self.damped = self.damped or kinetic < 0.5 * self.peak
        return self.damped and kinetic <= SNAP_KINETIC * self.peak


def _explicit_motion(problem: _Problem, rod: Rod, boundary: tuple):
    """Rods along the damped snap, from dynamics.simulate in chunks of
    SNAP_CHUNK steps of SNAP_DT times the stability limit; yields the settled ones."""
    omega = problem.material.bending_mode_frequency(1)
    dt = SNAP_DT * stable_time_step(rod)
    chunk = SNAP_CHUNK * dt
    decay = math.exp(-SNAP_DAMPING * omega * chunk)
    settling = _Settling()
    time = 0.0
    while time < SNAP_PERIODS * 2.0 * math.pi / omega:
        try:
            run = simulate(rod, boundary, n_steps=SNAP_CHUNK, dt=dt, sample_interval=chunk)
        except SimulationError as error:
            raise StaticsError(f"the snap after a loss of stability could not be followed: {error}") from None
        rod = run.final
        time += chunk
        settled = settling.update(float(run.energy("kinetic")[-1]))
        if settling.damped:
            rod.velocities *= decay
            rod.twist_rate *= decay
        if settled:
            yield rod


def _implicit_motion(problem: _Problem, rod: Rod, boundary: tuple):
    """The same damped motion as _explicit_motion, integrated by linearised backward Euler:
    (M / dt^2 + gamma M / dt + H) dq = -g + M v / dt, v <- dq / dt, with the lumped masses M of
    the dynamics (vertex masses, edge polar inertias), the Hessian H of the energy and the
    damping rate gamma (0 before the kinetic-energy peak). dt starts at SNAP_IMPLICIT_DT / omega_1
    (so the bending modes that snap are followed in time) and is halved where a step would raise
    kinetic plus elastic energy by more than SNAP_IMPLICIT_ENERGY times the kinetic energy, or move
    a vertex by more than MAX_STEP_POSITION L (an angle by more than that in rad), and grows back
    by 1.5 per accepted step; backward Euler damps the modes with omega dt >> 1 (the stiff stretch
    and twist waves, which an explicit step must resolve). Yields the settled rods; stops after
    SNAP_PERIODS periods or SNAP_IMPLICIT_STEPS tried steps."""
    omega = problem.material.bending_mode_frequency(1)
    dt_max = SNAP_IMPLICIT_DT / omega
    dt = dt_max
    n = n_dofs(rod.n_vertices)
    mass = np.empty(n)
    interleave(np.repeat(rod.vertex_mass[:, None], 3, axis=1), rod.link_inertia, mass)
    velocity = np.empty(n)
    interleave(rod.velocities, rod.twist_rate, velocity)
    velocity[problem.fixed] = 0.0
    point = _Point.at(problem, _State.of_rod(rod))
    settling = _Settling()
    kinetic = 0.5 * float(mass @ velocity ** 2)
    time = 0.0
    slack = 1e-9 * problem.energy_scale
    for _ in range(SNAP_IMPLICIT_STEPS):
        if time >= SNAP_PERIODS * 2.0 * math.pi / omega:
            return
        gamma = SNAP_DAMPING * omega if settling.damped else 0.0
        band = problem.hessian(point.state)
        band[BANDWIDTH] += mass * (1.0 / dt ** 2 + gamma / dt)
        factors = _BandedLU(band)
        rhs = -point.gradient + mass * velocity / dt
        rhs[problem.fixed] = 0.0
        step = factors.solve(rhs) if factors.ok else None
        if step is not None and np.all(np.isfinite(step)) and _step_size(problem, step) <= MAX_STEP_POSITION:
            trial = _move(problem, point, step)
            new_velocity = step / dt
            new_kinetic = 0.5 * float(mass @ new_velocity ** 2)
            # (a linearised step lengthens edges it turns, to second order: allow a little of that)
            allowed = point.energy + kinetic + SNAP_IMPLICIT_ENERGY * max(kinetic, new_kinetic) + slack
            if math.isfinite(trial.energy) and trial.energy + new_kinetic <= allowed:
                point, velocity, kinetic = trial, new_velocity, new_kinetic
                time += dt
                dt = min(dt_max, 1.5 * dt)
                if settling.update(kinetic):
                    out = rod.copy()
                    _store(out, point.state)
                    deinterleave(velocity, out.velocities, out.twist_rate)
                    yield out
                continue
        dt *= 0.5
        if dt < 1e-6 * dt_max:
            raise StaticsError("the snap after a loss of stability could not be followed: the "
                               "implicit step fell below 1e-6 of its start")


def _refine_fracture(material: Material, twist: float, sigma: float, below: Equilibrium,
                     above: Equilibrium | None, n_elements: int | None, solve: dict) -> Equilibrium:
    """Equilibrium at the D between above (stress < sigma) and below (>= sigma) where the peak stress equals sigma [Pa]."""
    if above is None:
        top = material.length * (1.0 - 1e-5)
        above = equilibrium(material, top, twist, n_elements=n_elements, **solve)
        if above.peak_stress >= sigma:
            raise ParameterError(
                f"stop_at_stress must exceed the peak stress {above.peak_stress:.6g} Pa of the nearly "
                f"straight twisted rod (twist {twist!r} rad is too close to yield); got {sigma!r}")
    known = [above, below]

    def excess(d: float) -> float:
        """Peak stress minus sigma [Pa] at end distance d [m]."""
        start = min(known, key=lambda eq: abs(eq.end_distance - d))
        eq = equilibrium(material, d, twist, initial=start, **solve)
        known.append(eq)
        return eq.peak_stress - sigma

    if below.peak_stress == sigma:
        return below
    root = brentq(excess, below.end_distance, above.end_distance,
                  xtol=1e-12 * material.length, rtol=4 * np.finfo(float).eps, maxiter=100)
    for eq in known:
        if eq.end_distance == root:
            return eq
    start = min(known, key=lambda eq: abs(eq.end_distance - root))
    return equilibrium(material, root, twist, initial=start, **solve)


def fracture_end_distance(material: Material, sigma_c: float | None = None, twist: float = 0.0,
                          criterion: str = "paper", n_elements: int | None = None,
                          d_min: float | None = None) -> tuple[float, Equilibrium]:
    """(D [m], Equilibrium) where the peak stress first reaches sigma_c [Pa] (default material.critical_stress)
    on loading at twist Tw [rad]; d_min [m] (default 0.05 L) is the smallest D searched."""
    twist = check_twist(twist)
    if sigma_c is None:
        if material.critical_stress is None:
            raise ParameterError("sigma_c must be given (> 0 Pa): the material has no critical_stress")
        sigma_c = material.critical_stress
    check_twist_below_yield(material, twist, sigma_c, criterion)
    d_min = 0.05 * material.length if d_min is None else d_min
    path = loading_path(material, twist, end_distances=48, d_min=d_min, n_elements=n_elements,
                        stop_at_stress=sigma_c, criterion=criterion)
    if path.fracture is None:
        reached = path.equilibria[-1].peak_stress
        raise ParameterError(f"sigma_c must be <= {reached:.6g} Pa, the peak stress at end_distance "
                             f"= {path.equilibria[-1].end_distance:g} m (d_min); got {sigma_c!r}")
    return path.fracture.end_distance, path.fracture
