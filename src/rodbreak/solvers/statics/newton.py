"""The equilibrium solver: safeguarded Newton with the analytic Hessian, Levenberg-Marquardt
fallback, convergence at the float64 floor, stepping off saddles."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import LinAlgError, cholesky_banded, eig_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs
from scipy import sparse
from scipy.sparse.linalg import eigsh

from .hessian import BANDWIDTH, deinterleave, interleave

from .problem import StaticsError, _Problem, _State


MAX_SHIFTS = 40              # Levenberg-Marquardt shift increases per Newton iteration
MIN_SHIFT = 1e-6             # first non-zero shift, relative to diag|H|
WATCHDOG = 3                 # full Newton steps allowed before the energy must have dropped
STEP_TOL = 1e-10             # Newton correction (positions / L, angles [rad]) of a roundoff-limited solve
MAX_ESCAPES = 3              # restarts from an unstable equilibrium along its softest mode
ESCAPE_POSITION = 0.02       # size of such a restart step / L
ESCAPE_TWIST = 0.5           # or in twist angle [rad]
DIRECT_EIGEN_DOFS = 500      # softest modes of larger Hessians by shift-invert Lanczos (_softest_mode)
ARMIJO = 1e-4                # sufficient-decrease factor of the energy tests
MAX_STEP_POSITION = 0.05     # largest vertex move per iteration / L
MAX_STEP_TWIST = 1.0         # largest twist-angle change per iteration [rad]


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
    dofs = np.empty(band.shape[1])
    interleave(state.x, state.theta, dofs)
    return _band_rounding(band, dofs, problem.fixed, problem.dof_scale)


@njit(cache=True)
def _band_rounding(band, dofs, fixed, scale):
    """max_r sum_c |H_rc| eps |q_c| / scale_r over the free rows (band layout of kernels.elastic)."""
    n = band.shape[1]
    eps = np.finfo(np.float64).eps
    floor = np.zeros(n)
    for c in range(n):
        rounding = eps * abs(dofs[c])
        for r in range(max(0, c - BANDWIDTH), min(n, c + BANDWIDTH + 1)):
            floor[r] += abs(band[BANDWIDTH + r - c, c]) * rounding
    for f in fixed:
        floor[f] = 0.0
    worst = 0.0
    for r in range(n):
        worst = max(worst, floor[r] / scale[r])
    return worst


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

