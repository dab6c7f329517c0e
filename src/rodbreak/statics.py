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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError, cholesky_banded, eig_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs
from scipy.optimize import brentq

from . import fracture, kernels
from .boundary import Hinged, assemble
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
MAX_ESCAPES = 3              # restarts from an unstable equilibrium along its softest mode
ESCAPE_POSITION = 0.02       # size of such a restart step / L
ESCAPE_TWIST = 0.5           # or in twist angle [rad]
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
                   rod._lengths.copy(), rod._kb.copy(), rod.reference_twist.copy())

    def moved(self, dx: np.ndarray, dtheta: np.ndarray, link_on: np.ndarray) -> "_State":
        """A new state moved by dx (M, 3) [m], dtheta (M-1,) [rad], frames time-parallel transported."""
        new = _State(self.x + dx, self.theta + dtheta, self.d1.copy(), self.tangent.copy(),
                     self.length.copy(), self.kb.copy(), self.ref_twist.copy())
        kernels.update_frames(new.x, link_on, new.tangent, new.length, new.d1, new.kb,
                              new.ref_twist)
        return new


@dataclass
class _Problem:
    """The discrete energy at fixed end distance and twist: constants and boundary arrays."""

    material: Material
    link_on: np.ndarray
    rest_length: np.ndarray
    stiffness: np.ndarray
    stage_link: np.ndarray
    stage_axis: np.ndarray
    stage_angle: np.ndarray
    stage_sign: np.ndarray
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
                   bc.stage_link, bc.stage_axis, bc.stage_angle, bc.stage_sign,
                   fixed_dofs(rod.n_vertices), scale, size, ei / length, roundoff_residual(mat, rod.n_links))

    def evaluate(self, state: _State) -> tuple[float, np.ndarray, np.ndarray]:
        """(energy [J], gradient over DOFs with fixed ones zeroed (4M-1,), vertex forces (M, 3) [N])."""
        force = np.zeros_like(state.x)
        torque = np.zeros_like(state.theta)
        energy = np.zeros(kernels.N_ENERGY)
        kernels.internal_forces(state.x, state.theta, self.link_on, state.tangent, state.length,
                                state.kb, state.ref_twist, state.d1, self.rest_length,
                                self.stiffness, self.stage_link, self.stage_axis,
                                self.stage_angle, force, torque, energy)
        gradient = np.empty(n_dofs(state.x.shape[0]))
        interleave(-force, -torque, gradient)
        gradient[self.fixed] = 0.0
        return float(energy[2:5].sum()), gradient, force

    def hessian(self, state: _State) -> np.ndarray:
        """Banded Hessian (2 BANDWIDTH + 1, 4M-1) with the fixed DOFs eliminated (identity rows and columns)."""
        band = np.empty((2 * BANDWIDTH + 1, n_dofs(state.x.shape[0])))
        assemble_hessian(self.link_on, state.tangent, state.length, state.kb, state.ref_twist,
                         state.theta, self.rest_length, self.stiffness, self.stage_link, band)
        eliminate_dofs(band, self.fixed)
        return band

    def measures(self, rod: Rod) -> tuple[np.ndarray, np.ndarray]:
        """Curvature [1/m] and twist density [rad/m] per vertex (M,), as dynamics.twist_density gives them."""
        curvature = np.zeros(rod.n_vertices)
        density = np.zeros(rod.n_vertices)
        kernels.joint_measures(rod.link_on, rod._kb, rod.reference_twist, rod.twist,
                               rod.rest_lengths, rod.d1, rod.tangents, self.stage_link,
                               self.stage_axis, self.stage_angle, self.stage_sign, curvature,
                               density)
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
    return _Point.at(problem, point.state.moved(dx, dtheta, problem.link_on))


def _sufficient_decrease(problem: _Problem, start: _Point, slope: float) -> float:
    """Energy [J] a step of directional derivative slope [J] from start must reach (Armijo, with roundoff slack)."""
    return start.energy + ARMIJO * slope + 1e-12 * (abs(start.energy) + problem.energy_scale)


def _watchdog(problem: _Problem, start: _Point, budget: int) -> tuple[_Point | None, int]:
    """Up to WATCHDOG full Newton steps; the first point with sufficient energy decrease, or None; and the Hessians used.

    Full steps are allowed to raise the energy on the way (a long linearised step stretches the
    stiff edges, which the next step restores), as long as they come back below the start.
    """
    point = start
    target = None
    for used in range(1, min(WATCHDOG, budget) + 1):
        step = _newton_step(problem.hessian(point.state), point.gradient, 0.0,
                            problem.material.length)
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


def _damped_step(problem: _Problem, start: _Point, shift: float) -> tuple[_Point, float]:
    """A monotone Levenberg-Marquardt step: the shift (relative to diag|H|) raised tenfold until the
    step is a descent direction that passes the Armijo energy test; (point, shift used)."""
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


def _newton(problem: _Problem, state: _State, tol: float, max_iter: int) -> tuple[_Point, int, float]:
    """Safeguarded Newton iteration to a zero of the gradient; (point, Hessian evaluations, residual).

    With no shift, full Newton steps under a watchdog (_watchdog); where they fail, monotone
    Levenberg-Marquardt steps (H + shift diag|H|) p = -g with an Armijo energy test, the shift
    raised tenfold on failure and lowered tenfold on success, back to plain Newton.
    """
    point = _Point.at(problem, state)
    residual = problem.residual(point.gradient)
    if not math.isfinite(residual):
        raise StaticsError("the initial shape has non-finite forces: give a different initial shape")
    shift = 0.0
    iterations = 0
    while residual > tol:
        if iterations >= max_iter:
            raise StaticsError(
                f"equilibrium not converged after max_iter = {max_iter} Newton iterations: residual "
                f"{residual:.3g} > tol = {tol:.3g}; raise max_iter, loosen tol or start from a nearer shape")
        if shift == 0.0:
            found, used = _watchdog(problem, point, max_iter - iterations)
            iterations += used
            if found is not None:
                point = found
                residual = problem.residual(point.gradient)
                continue
            shift = MIN_SHIFT
            if iterations >= max_iter:
                continue
        point, shift = _damped_step(problem, point, shift)
        iterations += 1
        residual = problem.residual(point.gradient)
        shift = 0.0 if shift <= MIN_SHIFT else 0.1 * shift
    return point, iterations, residual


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


def _escape_step(problem: _Problem, point: _Point, upper: np.ndarray) -> np.ndarray:
    """A DOF step (4M-1,) along the softest mode, sized to ESCAPE_POSITION L (or ESCAPE_TWIST rad), signed downhill."""
    _, vectors = eig_banded(upper, lower=False, select="i", select_range=(0, 0), check_finite=False)
    mode = vectors[:, 0] * problem.dof_length
    mode[problem.fixed] = 0.0
    positions = np.max(np.abs(np.delete(mode, np.s_[3::4])))
    angles = np.max(np.abs(mode[3::4]))
    size = min(ESCAPE_POSITION * problem.material.length / positions if positions > 0 else np.inf,
               ESCAPE_TWIST / angles if angles > 0 else np.inf)
    step = size * mode
    down = [_move(problem, point, sign * step) for sign in (1.0, -1.0)]
    return step if down[0].energy <= down[1].energy else -step


def _stable_equilibrium(problem: _Problem, state: _State, tol: float, max_iter: int) -> tuple[_Point, int, float, bool]:
    """Newton to an equilibrium; if it is unstable (a saddle such as the straight compressed rod),
    step off along the softest mode and solve again, up to MAX_ESCAPES times.
    (point, iterations, residual, stable)."""
    iterations = 0
    for escape in range(MAX_ESCAPES + 1):
        try:
            point, used, residual = _newton(problem, state, tol, max_iter - iterations)
        except StaticsError as error:
            if escape == 0:
                raise
            raise StaticsError(
                f"{error} (after stepping off an unstable equilibrium: past a loss of stability the "
                "stable state may be far away, e.g. the rod snaps)") from None
        iterations += used
        upper = _symmetric_band(problem, point)
        stable = _is_positive_definite(upper)
        if stable or escape == MAX_ESCAPES:
            return point, iterations, residual, stable
        dx = np.empty_like(point.state.x)
        dtheta = np.empty_like(point.state.theta)
        deinterleave(_escape_step(problem, point, upper), dx, dtheta)
        state = point.state.moved(dx, dtheta, problem.link_on)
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
    converged (always True: unconverged solves raise StaticsError).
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
            force: np.ndarray, stable: bool) -> Equilibrium:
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
        iterations=iterations, residual=residual, stable=stable)


# --- public API ---------------------------------------------------------------------------

def equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                n_elements: int | None = None, initial=None, tol: float = DEFAULT_TOL,
                max_iter: int = DEFAULT_MAX_ITER, criterion: str = "paper") -> Equilibrium:
    """Equilibrium at end distance D [m] (0 < D < L) and twist Tw [rad] between hinged rotary stages.

    n_elements defaults to 50 (or the initial's); initial (Rod or Equilibrium) is scaled in x to D,
    otherwise the closed-form elastica with uniform twist is the start; tol is the dimensionless
    residual (module docstring), raised to ROUNDOFF_MARGIN times roundoff_residual (the float64
    floor of the stiff stretch forces) where smaller. Raises StaticsError if Newton does not
    converge in max_iter iterations (Hessian evaluations).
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
    boundary = boundary_conditions(twist)
    problem = _Problem.build(rod, boundary)
    tol = max(tol, ROUNDOFF_MARGIN * problem.roundoff)
    point, iterations, residual, stable = _stable_equilibrium(problem, _State.of_rod(rod), tol,
                                                              int(max_iter))
    state = point.state
    rod.positions[:] = state.x
    rod.twist[:] = state.theta
    rod.d1[:] = state.d1
    rod.tangents[:] = state.tangent
    rod.reference_twist[:] = state.ref_twist
    rod.update_frames()
    return _result(rod, problem, boundary, end_distance, twist, criterion, iterations, residual,
                   point.energy, point.force, stable)


def loaded_equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                       n_elements: int | None = None, criterion: str = "paper",
                       n_steps: int = 16) -> Equilibrium:
    """The equilibrium an experiment reaches at end distance D [m]: twisted by Tw [rad] nearly
    straight, then bent in n_steps of continuation (a twisted rod can hold two stable shapes at
    one D, and the loading history picks one); where the branch is lost on the way, the state the
    rod snaps to, solved afresh at D. At zero twist the elastica start is on the branch already."""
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
    assemble_hessian(problem.link_on, state.tangent, state.length, state.kb, state.ref_twist,
                     state.theta, problem.rest_length, problem.stiffness, problem.stage_link, full)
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
    sqrt(1 - D/L)). Each step starts from the previous shape scaled in x. With stop_at_stress
    [Pa] the path stops where the peak stress first reaches it, and D is refined by brentq to
    the point of equality, which becomes the last step.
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
            start = previous if len(steps) < 2 else _secant_predictor(steps[-2], previous, d)
            eq = equilibrium(material, d, twist, initial=start, **solve)
        if stop_at_stress is not None and eq.peak_stress >= stop_at_stress:
            upper = previous if previous is not None else None
            found = _refine_fracture(material, twist, stop_at_stress, eq, upper, n_elements, solve)
            steps.append(found)
            return LoadingPath(twist, criterion, stop_at_stress, steps, found)
        steps.append(eq)
        previous = eq
    return LoadingPath(twist, criterion, stop_at_stress, steps, None)


def _secant_predictor(older: Equilibrium, last: Equilibrium, end_distance: float) -> Rod:
    """A rod extrapolated linearly in D from two equilibria (positions and twist angles) to end_distance [m]."""
    f = (end_distance - last.end_distance) / (last.end_distance - older.end_distance)
    rod = last.rod.copy()
    rod.positions += f * (last.rod.positions - older.rod.positions)
    rod.twist += f * (last.rod.twist - older.rod.twist)
    return rod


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
