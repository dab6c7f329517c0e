"""Equilibria at given end distance and twist: initial shapes, the Equilibrium result, relaxation
of a moved shape, the shape derivative dx/dD."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model import fracture
from ...rods.der import kernels
from ...model.boundary import assemble
from ..planar_elastica import solve_end_distance
from .hessian import BANDWIDTH, assemble_hessian, band_to_dense, deinterleave, n_dofs
from ...errors import ParameterError
from ...model.material import Material
from ...rods.der.rod import Rod, check_elements

from .newton import MAX_ESCAPES, _BandedLU, _stable_equilibrium
from .problem import (DEFAULT_ELEMENTS, DEFAULT_MAX_ITER, DEFAULT_TOL, ROUNDOFF_MARGIN, STRAIGHT,
                      StaticsError, _Problem, _State, _held_dofs, boundary_conditions, check_end_distance,
                      check_twist, statics_boundary)


def _uniform_twist(rod: Rod, twist: float, conditions: tuple | None = None) -> np.ndarray:
    """Twist angles (M-1,) [rad] giving the uniform density Tw / L against the rod's frames and stages
    (density 0 where only one end grips the twist; default conditions: boundary_conditions(twist))."""
    bc = assemble(rod, boundary_conditions(twist) if conditions is None else conditions)
    density = twist / rod.material.length if bc.stage_link.size >= 2 else 0.0
    h = rod.rest_lengths
    theta = np.empty(rod.n_links)
    start = np.flatnonzero(bc.stage_sign > 0.0)
    if start.size:
        offset = kernels.stage_offset(bc.stage_axis[start[0]], rod.d1, rod.tangents, 0)
        theta[0] = 0.5 * density * h[0] - offset + bc.stage_angle[start[0]]
    else:
        theta[0] = 0.5 * density * h[0]
    for j in range(1, rod.n_links):
        theta[j] = theta[j - 1] + 0.5 * density * (h[j - 1] + h[j]) - rod.reference_twist[j]
    if not start.size and bc.stage_link.size:   # only the far end grips: its stage sets the angles
        last = rod.n_links - 1
        offset = kernels.stage_offset(bc.stage_axis[0], rod.d1, rod.tangents, last)
        theta += bc.stage_angle[0] - offset - theta[last]
    return theta


def _end_kinds(rod: Rod, conditions: tuple) -> tuple[str, str]:
    """How the conditions hold each end of the rod, (start, end): "clamped" (the end edge held),
    "held" (the end vertex held) or "free"."""
    fixed = set(_held_dofs(assemble(rod, conditions), rod.n_vertices).tolist())
    kinds = []
    for vertex, neighbour in ((0, 1), (rod.n_vertices - 1, rod.n_vertices - 2)):
        if {4 * neighbour, 4 * neighbour + 1, 4 * neighbour + 2} <= fixed:
            kinds.append("clamped")
        elif fixed & {4 * vertex, 4 * vertex + 1, 4 * vertex + 2}:
            kinds.append("held")
        else:
            kinds.append("free")
    return kinds[0], kinds[1]


def _pinned_positions(end_distance: float, length: float, s: np.ndarray) -> np.ndarray:
    """The pinned-pinned elastica (M, 3) [m] of length L at end distance D at arc lengths s, ends on the x axis."""
    x, y, _, _ = solve_end_distance(end_distance, length).shape(s)
    positions = np.stack([x, y, np.zeros_like(s)], axis=1)
    positions[0] = 0.0
    positions[-1] = (end_distance, 0.0, 0.0)
    return positions


def _clamped_positions(end_distance: float, length: float, s: np.ndarray, kinds: tuple[str, str]) -> np.ndarray:
    """The first-mode elastica (M, 3) [m] of a rod with clamped ends (kinds "clamped", "clamped"),
    one clamped and one free end, or else the pinned one, at arc lengths s (0 to L). The clamped
    elastica is the pinned elastica of half the length and end distance, in pieces: a half lobe, a
    whole lobe mirrored, a half lobe (inflections at L/4 and 3 L/4); the clamped-free one is half of
    the pinned elastica of twice the length."""
    if kinds == ("clamped", "clamped"):
        half = solve_end_distance(0.5 * end_distance, 0.5 * length)
        lobe = 0.5 * length
        x, y, _, _ = half.shape(np.clip(np.concatenate([s + 0.5 * lobe, s - 0.5 * lobe, s - 1.5 * lobe]), 0, lobe))
        x, y = x.reshape(3, -1), y.reshape(3, -1)
        top = half.max_deflection
        first = (x[0] - 0.5 * half.end_distance, top - y[0])
        middle = (0.5 * half.end_distance + x[1], top + y[1])
        last = (1.5 * half.end_distance + x[2], top - y[2])
        pieces = np.where(s < 0.5 * lobe, 0, np.where(s <= 1.5 * lobe, 1, 2))
        px = np.choose(pieces, (first[0], middle[0], last[0]))
        py = np.choose(pieces, (first[1], middle[1], last[1]))
        return np.stack([px, py, np.zeros_like(s)], axis=1)
    if "free" in kinds:
        double = solve_end_distance(2.0 * end_distance, 2.0 * length)
        clamped_first = kinds[0] == "clamped"
        x, y, _, _ = double.shape(s + length if clamped_first else s)
        positions = np.stack([x - x[0], y - (double.max_deflection if clamped_first else 0.0), np.zeros_like(s)],
                             axis=1)
        if not clamped_first:
            positions[:, 1] -= positions[-1, 1]
        return positions
    return _pinned_positions(end_distance, length, s)


def _start_shape(material: Material, end_distance: float, n_elements: int, kinds: tuple[str, str]) -> np.ndarray:
    """Positions (M, 3) [m] of the closed-form elastica the ends' kinds (_end_kinds) make at end distance D."""
    s = np.linspace(0.0, material.length, n_elements + 1)
    if kinds in (("held", "held"), ("free", "free")):
        return _pinned_positions(end_distance, material.length, s)
    return _clamped_positions(end_distance, material.length, s, kinds)


def _hold(positions: np.ndarray, fixed: np.ndarray, end_distance: float, edge: float) -> None:
    """Set the held DOFs (K,) of positions (M, 3) [m] in place: the start vertex at 0, the last at (D, 0, 0),
    their neighbours on the x axis an edge [m] in (a clamp's end edge; a hinge's neighbour z = 0)."""
    target = np.zeros_like(positions)
    target[1, 0] = edge
    target[-2, 0] = end_distance - edge
    target[-1, 0] = end_distance
    vertex, axis = fixed // 4, fixed % 4
    positions[vertex, axis] = target[vertex, axis]


def _elastica_rod(material: Material, end_distance: float, twist: float, n_elements: int,
                  conditions: tuple | None = None) -> Rod:
    """The discrete rod on the closed-form planar elastica at end distance D, twist spread uniformly
    (the pinned one for the default hinged stages, else the one of the conditions' kinds of ends)."""
    length = material.length
    s = np.linspace(0.0, length, n_elements + 1)
    if conditions is None:
        positions = _pinned_positions(end_distance, length, s)
    else:
        straight = Rod.from_centerline(material, np.outer(s, (end_distance / length, 0.0, 0.0)))
        positions = _start_shape(material, end_distance, n_elements, _end_kinds(straight, conditions))
        _hold(positions, _held_dofs(assemble(straight, conditions), straight.n_vertices), end_distance,
              length / n_elements)
    rod = Rod.from_centerline(material, positions)
    rod.twist[:] = _uniform_twist(rod, twist, conditions)
    return rod


def _rod_from_initial(material: Material, end_distance: float, twist: float,
                      initial, conditions: tuple | None = None) -> Rod:
    """A copy of the initial rod (or Equilibrium's rod) with x scaled to the end distance, the held DOFs
    of the conditions (default: the hinges of boundary_conditions(twist)) imposed."""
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
    if conditions is None:
        positions[0] = 0.0
        positions[-1] = (end_distance, 0.0, 0.0)
        positions[1, 2] = positions[-2, 2] = 0.0
        kinds = ("held", "held")
    else:
        fixed = _held_dofs(assemble(initial, conditions), initial.n_vertices)
        _hold(positions, fixed, end_distance, material.length / n_links)
        kinds = _end_kinds(initial, conditions)
    if np.max(np.abs(positions[:, 1:])) < STRAIGHT * material.length:
        # seed the imperfection that leaves the straight state: the elastica bulge to +y
        positions = _start_shape(material, end_distance, n_links, kinds)
        if conditions is not None:
            _hold(positions, fixed, end_distance, material.length / n_links)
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


@dataclass
class Equilibrium:
    """An equilibrium of the discrete rod at end distance D [m] and twist Tw [rad], SI units.

    rod: the Rod in equilibrium (start dynamics from it with `boundary`); arc_length, curvature
    [1/m], twist_density [rad/m], stress [Pa] per vertex (M,); positions (M, 3) [m]; peak_stress
    [Pa] and its vertex peak_index; kappa_max [1/m]; energy [J] (stretch + bend + twist + stages,
    plus P x_end for an end_load P); end_force [N] compressive load along x (the reaction on the
    vertices each end holds along x, a clamp's two; at a free end its load); end_torque [N m]
    twisting moment of the stages (GJ times the end twist density, at the gripping end where one
    end grips); iterations, residual (dimensionless,
    see module docstring), stable (the symmetric part of the constrained Hessian is positive
    definite; the solver steps off saddles, so False only where no stable state was found),
    converged (always True: unconverged solves raise StaticsError), tolerance (the residual bound
    the solve was accepted under: tol raised to the float64 floor, see _newton; residual <= it),
    snapped (True where a loading path lost its branch and the state came from following the
    snap with damped dynamics, see loading_path); end_load [N] the dead load on a free end (None
    where there is none). With a free end, end_distance is the distance the end vertex reached.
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
    end_load: float | None = None

    def __repr__(self) -> str:
        """D, Tw, vertices, peak stress and where, kappa_max, end load and the solve, without arrays."""
        state = ("stable" if self.stable else "unstable") + (", snapped" if self.snapped else "")
        return (f"Equilibrium(D = {self.end_distance * 100:.4g} cm, Tw = {math.degrees(self.twist):.4g} deg, "
                f"{len(self.arc_length)} vertices, peak {self.criterion} stress {self.peak_stress / 1e6:.3g} MPa "
                f"at s = {self.arc_length[self.peak_index] * 100:.3g} cm, kappa_max = {self.kappa_max:.3g} 1/m, "
                f"end force {self.end_force:.3g} N, end torque {self.end_torque:.3g} N m, {state}, "
                f"{self.iterations} iterations, residual {self.residual:.2g})")

    def stress_profile(self, criterion: str = "paper") -> np.ndarray:
        """Effective stress per vertex (M,) [Pa] under another criterion."""
        return fracture.stress_profile(self.curvature, self.twist_density, self.rod.material,
                                       criterion)

    @property
    def out_of_plane(self) -> float:
        """Largest |z| of the centre line [m] (zero for a planar shape)."""
        return float(np.max(np.abs(self.positions[:, 2])))


def _end_reactions(force: np.ndarray, fixed: np.ndarray) -> tuple[float, float]:
    """Axial internal forces (start, end) [N] at the ends: summed over each end's vertices held along
    x (the end vertex, and its neighbour for a clamp), the end vertex's own at a free end."""
    last = force.shape[0] - 1
    out = []
    for vertices in ((0, 1), (last, last - 1)):
        held = [v for v in vertices if np.any(fixed == 4 * v)] or [vertices[0]]
        out.append(float(np.sum(force[held, 0])))
    return out[0], out[1]


def _result(rod: Rod, problem: _Problem, boundary: tuple, end_distance: float, twist: float,
            criterion: str, iterations: int, residual: float, energy: float,
            force: np.ndarray, stable: bool, tolerance: float = math.nan) -> Equilibrium:
    """Collect the measures of a converged rod into an Equilibrium."""
    curvature, density = problem.measures(rod)
    stress = fracture.stress_profile(curvature, density, rod.material, criterion)
    peak = int(np.argmax(stress))
    start_force, end_force = _end_reactions(force, problem.fixed)
    gripped = problem.stages.stage_sign
    if gripped.size == 2:
        torque_density = 0.5 * (density[0] + density[-1])
    else:   # one end grips the twist (the other is free of torque)
        torque_density = float(np.sum(density[[0 if sign > 0 else -1 for sign in gripped]]))
    if problem.load is not None or not np.any(problem.fixed == 4 * (rod.n_vertices - 1)):
        end_distance = float(rod.positions[-1, 0] - rod.positions[0, 0])
    return Equilibrium(
        rod=rod, boundary=boundary, end_distance=end_distance, twist=twist, criterion=criterion,
        arc_length=rod.arc_length, positions=rod.positions.copy(), curvature=curvature,
        twist_density=density, stress=stress, peak_stress=float(stress[peak]), peak_index=peak,
        kappa_max=float(np.max(curvature)), energy=energy,
        end_force=float(0.5 * (end_force - start_force)),
        end_torque=float(rod.material.twist_stiffness * torque_density),
        iterations=iterations, residual=residual, stable=stable, tolerance=tolerance, end_load=problem.load)


def equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                n_elements: int | None = None, initial=None, tol: float = DEFAULT_TOL,
                max_iter: int = DEFAULT_MAX_ITER, criterion: str = "paper", boundary=None,
                end_load: float | None = None) -> Equilibrium:
    """Equilibrium at end distance D [m] (0 < D < L) and twist Tw [rad] between hinged rotary stages,
    or the ends of `boundary`.

    boundary: a tuple of boundary conditions (Clamped, Hinged, Pinned, Free; default the hinged
    rotary stages of boundary_conditions(twist)); statics holds what they hold in dynamics (their
    constraints' DOFs at the start vertex 0, the end vertex (D, 0, 0) and, for a clamp, the end edges
    along x; their stages), with the stage at the "end" turned on by Tw; ParameterError (naming
    boundary) where they move, or leave a rigid-body motion free. end_load [N]: a dead compressive
    load along -x on the last vertex of a Free("end") (a load-controlled end; D is then the start
    shape's and the result's end_distance the one reached).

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
    conditions = None if boundary is None else statics_boundary(boundary, twist)
    if initial is None:
        n = DEFAULT_ELEMENTS if n_elements is None else check_elements(n_elements)
        rod = _elastica_rod(material, end_distance, twist, n, conditions)
    else:
        rod = _rod_from_initial(material, end_distance, twist, initial, conditions)
        if n_elements is not None and check_elements(n_elements) != rod.n_links:
            raise ParameterError(f"n_elements must match the initial shape's {rod.n_links} elements, "
                                 f"got {n_elements!r}")
    try:
        return _solve(rod, end_distance, twist, tol, int(max_iter), criterion, conditions=conditions,
                      end_load=end_load)
    except StaticsError as error:
        saddle = getattr(error, "saddle_rod", None)
        if saddle is None or not _snaps(conditions, twist, end_load):
            raise
        from .snap import _snap

        try:   # Newton lost its way from the saddle: follow the snap as loading_path does
            return _snap(material, twist, end_distance, saddle,
                         dict(tol=tol, max_iter=int(max_iter), criterion=criterion), conditions)
        except StaticsError:
            raise error from None


def _snaps(conditions: tuple | None, twist: float, end_load: float | None) -> bool:
    """Whether a lost branch can be followed by _snap: under any ends held in place (a dead end load
    is not: its snap has no end distance to settle at)."""
    return end_load is None


def _solve(rod: Rod, end_distance: float, twist: float, tol: float, max_iter: int, criterion: str,
           escapes: int = MAX_ESCAPES, conditions: tuple | None = None,
           end_load: float | None = None) -> Equilibrium:
    """Newton from the rod's shape (held DOFs already in place) to the Equilibrium (the rod is changed
    in place) under the conditions (statics_boundary's; None: boundary_conditions(twist)) and dead
    end load [N]; escapes: restarts allowed from unstable equilibria. On StaticsError the rod holds
    the last state Newton reached, and error.saddle_rod (or None) the unstable equilibrium last
    stepped off."""
    boundary = boundary_conditions(twist) if conditions is None else conditions
    problem = _Problem.build(rod, boundary, end_load)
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
    state.store(rod)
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
    return _solve(rod, eq.end_distance, eq.twist, tol, int(max_iter), eq.criterion, conditions=eq.boundary,
                  end_load=eq.end_load)


def end_distance_derivative(eq: Equilibrium) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives along the equilibrium branch: d positions / dD (M, 3) [m/m] and d twist / dD (M-1,) [rad/m].

    From the Hessian: H_ff dq_f = -H_f,x_end with the end vertex (and a clamp's neighbour) moved by dD
    (exact to first order; the twist angles against frames carried by time-parallel transport).
    """
    problem = _Problem.build(eq.rod, eq.boundary, eq.end_load)
    state = _State.of_rod(eq.rod)
    n = n_dofs(state.x.shape[0])
    last = state.x.shape[0] - 1
    moved = [4 * v for v in (last, last - 1) if np.any(problem.fixed == 4 * v)]   # x of the held end
    if problem.load is not None or not moved:
        raise ParameterError("end_distance_derivative needs the end held along x (not a Free end)")
    full = np.empty((2 * BANDWIDTH + 1, n))
    assemble_hessian(state.geometry(problem.link_on, problem.rest_length), problem.stiffness,
                     problem.stages.stage_link, full)
    column = np.zeros(n)
    for end_x in moved:
        rows = np.arange(max(0, end_x - BANDWIDTH), min(n, end_x + BANDWIDTH + 1))
        column[rows] += full[BANDWIDTH + rows - end_x, end_x]
    rhs = -column
    rhs[problem.fixed] = 0.0
    factors = _BandedLU(problem.hessian(state))
    if not factors.ok:
        raise StaticsError("the Hessian of this equilibrium is singular (a bifurcation point): "
                           "its derivative along D is not defined")
    dq = factors.solve(rhs)
    dq[moved] = 1.0
    dx = np.empty_like(state.x)
    dtheta = np.empty_like(state.theta)
    deinterleave(dq, dx, dtheta)
    return dx, dtheta



def straight_equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                         n_elements: int | None = None, boundary=None, criterion: str = "paper",
                         tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER) -> Equilibrium:
    """The straight equilibrium at end distance D [m] (> 0; D > L stretches the rod) and twist Tw [rad]
    (uniform twist density, the ends as for equilibrium), stable or not: Newton from the straight
    rod without stepping off saddles (.stable says whether it holds; lowest_eigenvalue how firmly)."""
    d = float(end_distance)
    if not (math.isfinite(d) and d > 0.0):
        raise ParameterError(f"end_distance must be > 0 m, got {end_distance!r}")
    twist = check_twist(twist)
    fracture.criterion_code(criterion)
    n = DEFAULT_ELEMENTS if n_elements is None else check_elements(n_elements)
    conditions = statics_boundary(boundary, twist)
    s = np.linspace(0.0, material.length, n + 1)
    rod = Rod.from_centerline(material, np.outer(s, (d / material.length, 0.0, 0.0)))
    rod.twist[:] = _uniform_twist(rod, twist, conditions)
    return _solve(rod, d, twist, float(tol), int(max_iter), criterion, escapes=0, conditions=conditions)


def lowest_eigenvalue(eq: Equilibrium) -> float:
    """The smallest real part of the eigenvalues of eq's Hessian (the Jacobian of the force) over its
    free DOFs, in units of EI / L with positions measured in L (dimensionless): through zero where the
    equilibrium branches (Euler's load, Greenhill's twisting moment of a straight rod). A stage on an
    end edge that may tilt (Pinned with a twist_angle) acts as Greenhill's axial moment, which is not
    conservative: the Jacobian is then not symmetric, and it is its own eigenvalues, not those of its
    symmetric part (Equilibrium.stable), that say where the straight rod leaves. Dense: meshes of up
    to a few hundred elements."""
    problem = _Problem.build(eq.rod, eq.boundary, eq.end_load)
    dense = band_to_dense(problem.hessian(_State.of_rod(eq.rod)))
    free = np.setdiff1d(np.arange(dense.shape[0]), problem.fixed)
    size = problem.dof_length[free]
    jacobian = dense[np.ix_(free, free)] * np.outer(size, size) / problem.energy_scale
    return float(np.min(np.linalg.eigvals(jacobian).real))
