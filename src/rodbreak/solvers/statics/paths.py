"""Loading paths: the experiment's history (twist, then bend), continuation with a predictor, the
fracture end distance where the peak stress reaches sigma_c."""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ...model import fracture
from ..planar_elastica import solve_end_distance, solve_max_curvature
from ...errors import ParameterError
from ...model.material import Material
from ...rods.der.rod import Rod

from .equilibrium import Equilibrium, _rod_from_initial, _snaps, _solve, end_distance_derivative, equilibrium
from .problem import (DEFAULT_MAX_ITER, DEFAULT_TOL, StaticsError, check_end_distance, check_twist,
                      check_twist_below_yield, statics_boundary)
from .snap import _snap


#: a loading path starts where 1 - D / L is START_GAP (the rod barely bent): D = NEARLY_STRAIGHT L
START_GAP = 1e-3
NEARLY_STRAIGHT = 1.0 - START_GAP
#: continuation steps of a loading path (loading_path)
PATH_STEPS = 32
#: half width / L of the bracket about the elastica's fracture point at zero twist
UNTWISTED_BRACKET = 2e-3
#: the fracture end distance is found to this times L: the peak stress of a solve is only known
#: to about 1e-10 of itself (solver tolerance), below which a root find chases noise
ROOT_XTOL = 1e-10
CONTINUATION_MAX_ITER = 50   # Newton iterations from a path's predictor before its branch counts as lost
#: steps, evenly spaced in s = sqrt(1 - D / L), on which the elastica is scanned for the first D where
#: a joint reaches its own strength (_untwisted_weakest_link) before brentq refines it
ELASTICA_SCAN_STEPS = 64
#: the canonical loading ladder of twisted rods: steps evenly spaced by LADDER_STEP in
#: s = sqrt(1 - D / L) from s = sqrt(START_GAP) (16 steps down to D = 2 L / 3); a D is reached
#: from the ladder's steps above it, so its equilibrium does not depend on the Ds loaded before
LADDER_STEP = 0.036
#: loading ladders a LoadingLadders keeps (one per material, twist, mesh and criterion)
KEPT_LADDERS = 8


def _solve_options(criterion: str, boundary=None) -> dict:
    """The Newton settings and boundary conditions (None: the hinged stages) every step of a loading
    path is solved with."""
    return dict(tol=DEFAULT_TOL, max_iter=DEFAULT_MAX_ITER, criterion=criterion, boundary=boundary)


def ladder_end_distance(length: float, k: int) -> float:
    """End distance [m] of step k of the canonical loading ladder of a rod of this length [m]."""
    return length * (1.0 - (math.sqrt(START_GAP) + k * LADDER_STEP) ** 2)


class LoadingLadders:
    """The equilibria of the canonical loading ladder per (material, twist, n_elements, criterion),
    computed as far down as asked and kept (the KEPT_LADDERS last used), so that loading a rod
    at many end distances of one twist solves each ladder step once. What it holds changes speed
    only: every step is the same function of its key whoever asks first."""

    def __init__(self, max_ladders: int = KEPT_LADDERS) -> None:
        self.max_ladders = int(max_ladders)
        self._ladders: OrderedDict = OrderedDict()

    def step(self, material: Material, twist: float, k: int, n_elements: int | None,
             criterion: str, boundary=None) -> Equilibrium:
        """Step k >= 0 of the ladder (StaticsError where the path cannot be followed there) between the
        ends of boundary (None: the hinged stages)."""
        key = (material, float(twist), n_elements, criterion)
        if boundary is not None:
            key += (tuple(boundary),)
        steps = self._ladders.pop(key, [])
        self._ladders[key] = steps
        while len(self._ladders) > self.max_ladders:
            self._ladders.popitem(last=False)
        solve = _solve_options(criterion, boundary)
        while len(steps) <= k:
            d = ladder_end_distance(material.length, len(steps))
            if not steps:
                steps.append(equilibrium(material, d, twist, n_elements=n_elements, **solve))
            else:
                steps.append(_next_step(material, twist, steps, d, solve))
        return steps[k]

    def steps_above(self, material: Material, twist: float, end_distance: float,
                    n_elements: int | None, criterion: str, boundary=None) -> list[Equilibrium]:
        """The ladder's steps at D > end_distance [m], in loading order."""
        out, k = [], 0
        while ladder_end_distance(material.length, k) > end_distance:
            out.append(self.step(material, twist, k, n_elements, criterion, boundary))
            k += 1
        return out


def loaded_equilibrium(material: Material, end_distance: float, twist: float = 0.0,
                       n_elements: int | None = None, criterion: str = "paper",
                       ladders: LoadingLadders | None = None, boundary=None) -> Equilibrium:
    """The equilibrium an experiment reaches at end distance D [m]: twisted by Tw [rad] nearly
    straight, then bent along the canonical loading ladder down to D (a twisted rod can hold two
    stable shapes at one D, and the loading history picks one); where the branch is lost on the
    way, the state the rod snaps to, followed with damped dynamics (_snap), and the path
    continued on the new branch to D (if even that fails, the state solved afresh at D). At zero
    twist the elastica start is on the branch already. ladders: the LoadingLadders to take the
    steps above D from and keep them in (the same result, faster for many Ds of one twist).
    boundary: the ends (as for equilibrium; default the hinged stages)."""
    d = check_end_distance(end_distance, material.length)
    twist = check_twist(twist)
    fracture.criterion_code(criterion)
    if twist == 0.0 or d >= NEARLY_STRAIGHT * material.length:
        return equilibrium(material, d, twist, n_elements=n_elements, criterion=criterion, boundary=boundary)
    statics_boundary(boundary, twist)   # refused before any solve
    ladders = LoadingLadders(1) if ladders is None else ladders
    try:
        steps = ladders.steps_above(material, twist, d, n_elements, criterion, boundary)
        solve = _solve_options(criterion, boundary)
        return _next_step(material, twist, steps, d, solve)
    except StaticsError:
        return equilibrium(material, d, twist, n_elements=n_elements, criterion=criterion, boundary=boundary)


def critical_curvature_at(material: Material, end_distance: float, twist: float = 0.0,
                          n_elements: int | None = None, boundary=None) -> float:
    """kappa_max [1/m] of the loaded equilibrium at end distance D [m] and twist Tw [rad] (maps a measured D at
    fracture to kappa_c)."""
    return loaded_equilibrium(material, end_distance, twist, n_elements=n_elements,
                              boundary=boundary).kappa_max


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
    """n_steps end distances (K,) [m] from NEARLY_STRAIGHT L down to d_min, evenly spaced in sqrt(1 - D/L) (about evenly in curvature)."""
    top, bottom = math.sqrt(START_GAP), math.sqrt(1.0 - d_min / length)
    if bottom <= top:
        raise ParameterError(f"d_min must be in (0, {NEARLY_STRAIGHT * length:g} m), got {d_min!r}")
    root_gap = np.linspace(top, bottom, n_steps)
    return length * (1.0 - root_gap ** 2)


def loading_path(material: Material, twist: float = 0.0, end_distances=None,
                 d_min: float | None = None, n_elements: int | None = None,
                 stop_at_stress: float | None = None, criterion: str = "paper",
                 tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER, boundary=None) -> LoadingPath:
    """Continuation in D from near-straight (NEARLY_STRAIGHT L) down to d_min (default 0.2 L) at twist Tw [rad].

    end_distances: decreasing array [m], or a number of steps (default PATH_STEPS, spaced evenly in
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
    boundary: the ends (as for equilibrium; default the hinged stages); a lost branch is followed
    through the snap for the hinged stages only (StaticsError for other ends).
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
    if not (math.isfinite(d_min) and 0.0 < d_min < NEARLY_STRAIGHT * length):
        raise ParameterError(f"d_min must be in (0, {NEARLY_STRAIGHT:g} L = {NEARLY_STRAIGHT * length:g} m), got {d_min!r}")
    if end_distances is None or np.ndim(end_distances) == 0:
        n_steps = PATH_STEPS if end_distances is None else end_distances
        if int(n_steps) != n_steps or n_steps < 1:
            raise ParameterError(f"end_distances as a number of steps must be an integer >= 1, got {n_steps!r}")
        distances = default_end_distances(length, int(n_steps), d_min)
    else:
        distances = np.asarray(end_distances, dtype=float).ravel()
        for d in distances:
            check_end_distance(d, length)
        if distances.size == 0 or np.any(np.diff(distances) >= 0.0):
            raise ParameterError("end_distances must be a non-empty, strictly decreasing sequence in (0, L)")
    statics_boundary(boundary, twist)   # refused before any solve
    solve = dict(tol=tol, max_iter=max_iter, criterion=criterion, boundary=boundary)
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
                found = _refine_fracture(material, twist, _PeakStress(stop_at_stress), eq, previous,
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
    an unstable equilibrium, the branch is lost and the rod snaps (_snap, under the same ends)."""
    boundary = solve.get("boundary")
    conditions = None if boundary is None else statics_boundary(boundary, twist)
    start = _rod_from_initial(material, end_distance, twist, _predictor(steps, end_distance), conditions)
    max_iter = min(int(solve["max_iter"]), CONTINUATION_MAX_ITER)
    try:
        eq = _solve(start, end_distance, twist, solve["tol"], max_iter, solve["criterion"], escapes=0,
                    conditions=conditions)
    except StaticsError:
        if not _snaps(conditions, twist, None):
            raise
        return _snap(material, twist, end_distance, start, solve, conditions)   # start: where Newton got to
    if eq.stable:
        return eq
    return _snap(material, twist, end_distance, eq.rod, solve, conditions)


@dataclass(frozen=True)
class _PeakStress:
    """The fracture point of a rod of uniform strength sigma [Pa]: where its peak stress reaches sigma."""

    sigma: float

    def excess(self, eq: Equilibrium) -> float:
        """Peak stress minus sigma [Pa]: >= 0 where the rod breaks."""
        return eq.peak_stress - self.sigma

    def scale(self, eq: Equilibrium) -> float:
        """The sigma_c [Pa] at which eq is on the point of fracture: its peak stress."""
        return eq.peak_stress

    #: what scale() is, for messages
    what = "the peak stress"
    #: whether a refined fracture point is the state nearest the root on its breaking side (else at the root)
    reached = False


@dataclass(frozen=True, eq=False)
class _WeakestLink:
    """The fracture point of a rod whose joints have their own strengths (M,) [Pa], drawn at the scale
    sigma [Pa] (inf where a joint may not break): where the stress first reaches a joint's own
    strength, max_i stress_i / strength_i = 1 (the weakest link under this load)."""

    sigma: float
    strengths: np.ndarray

    def load(self, eq: Equilibrium) -> float:
        """max_i stress_i / strength_i of an equilibrium (>= 1: a joint is at or past its strength)."""
        return float(np.max(eq.stress / self.strengths))

    def excess(self, eq: Equilibrium) -> float:
        """load(eq) - 1: >= 0 where the rod breaks."""
        return self.load(eq) - 1.0

    def scale(self, eq: Equilibrium) -> float:
        """The scale sigma_c [Pa] of these strengths at which eq is on the point of fracture."""
        return self.sigma * self.load(eq)

    what = "the scale of the joint strengths at which its weakest link breaks"
    reached = True


def _refine_fracture(material: Material, twist: float, point: "_PeakStress | _WeakestLink",
                     below: Equilibrium, above: Equilibrium | None, n_elements: int | None,
                     solve: dict) -> Equilibrium:
    """Equilibrium at the D between above (point.excess < 0) and below (>= 0) where point.excess is 0,
    found by brentq: the state at the root, or with point.reached the solved state nearest to it
    on its breaking side (brentq's last bracket: within 2 ROOT_XTOL L of the root), so that a joint
    is at or just past its own strength there."""
    if above is None:
        top = material.length * (1.0 - 1e-5)
        above = equilibrium(material, top, twist, n_elements=n_elements, **solve)
        if point.excess(above) >= 0.0:
            raise ParameterError(
                f"stop_at_stress must exceed {point.what} {point.scale(above):.6g} Pa of the nearly "
                f"straight twisted rod (twist {twist!r} rad is too close to yield); got {point.sigma!r}")
    known = [above, below]

    def excess(d: float) -> float:
        """point.excess at end distance d [m], Newton started from the line in
        s = sqrt(1 - D / L) through the two solved states nearest to d (one Newton iteration
        or two instead of four from the nearest state scaled to d)."""
        near = sorted(known, key=lambda eq: abs(eq.end_distance - d))[:2]
        eq = equilibrium(material, d, twist, initial=_predictor(near[::-1], d), **solve)
        known.append(eq)
        return point.excess(eq)

    if point.excess(below) == 0.0:
        return below
    root = brentq(excess, below.end_distance, above.end_distance,
                  xtol=ROOT_XTOL * material.length, rtol=4 * np.finfo(float).eps, maxiter=100)
    if point.reached:
        return max((eq for eq in known if point.excess(eq) >= 0.0), key=lambda eq: eq.end_distance)
    for eq in known:
        if eq.end_distance == root:
            return eq
    near = sorted(known, key=lambda eq: abs(eq.end_distance - root))[:2]
    return equilibrium(material, root, twist, initial=_predictor(near[::-1], root), **solve)


def _untwisted_fracture(material: Material, sigma: float, criterion: str, n_elements: int | None,
                        d_min: float) -> Equilibrium | None:
    """The fracture equilibrium of an untwisted rod without a loading path: the closed-form
    elastica is on the branch there, so the discrete fracture point lies within UNTWISTED_BRACKET
    L of the elastica's D* where kappa_max = kappa_c (Eq. 3 at zero twist); refined in that
    bracket. None where the bracket does not hold the root (the loading path is then taken)."""
    length = material.length
    kappa_c = fracture.critical_curvature(sigma, 0.0, material, criterion)
    try:
        d_star = solve_max_curvature(kappa_c, length).end_distance
    except ParameterError:
        return None
    return _untwisted_refined(material, _PeakStress(sigma), d_star, criterion, n_elements, d_min)


def _untwisted_refined(material: Material, point: "_PeakStress | _WeakestLink", d_star: float, criterion: str,
                       n_elements: int | None, d_min: float) -> Equilibrium | None:
    """The untwisted rod's fracture point refined in D* -+ UNTWISTED_BRACKET L, D* [m] the elastica's;
    None where that bracket does not hold it with stable equilibria at its ends."""
    length = material.length
    low, high = d_star - UNTWISTED_BRACKET * length, d_star + UNTWISTED_BRACKET * length
    if low <= d_min or high >= NEARLY_STRAIGHT * length:
        return None
    solve = _solve_options(criterion)
    below = equilibrium(material, low, 0.0, n_elements=n_elements, **solve)
    above = equilibrium(material, high, 0.0, n_elements=n_elements, **solve)
    if not (point.excess(below) >= 0.0 > point.excess(above) and below.stable and above.stable):
        return None
    return _refine_fracture(material, 0.0, point, below, above, n_elements, solve)


def _untwisted_weakest_link(material: Material, point: _WeakestLink, criterion: str,
                            d_min: float) -> Equilibrium | None:
    """The untwisted rod's weakest-link fracture point without a loading path: D* where the
    closed-form elastica's curvature first reaches a vertex's critical curvature (Eq. 3 at zero
    twist from its own strength), refined about D* as _untwisted_fracture does; None where that
    fails (the loading path is then taken)."""
    length = material.length
    s = np.linspace(0.0, length, point.strengths.size)
    untwisted = np.zeros(point.strengths.size)

    def excess(d: float) -> float:
        """max_i stress_i / strength_i - 1 of the elastica at end distance d [m]."""
        curvature = np.abs(solve_end_distance(d, length).shape(s)[3])
        return float(np.max(fracture.stress_profile(curvature, untwisted, material, criterion)
                            / point.strengths)) - 1.0

    scan = default_end_distances(length, ELASTICA_SCAN_STEPS, d_min)
    try:
        values = [excess(d) for d in scan]
        first = next((k for k, v in enumerate(values) if v >= 0.0), None)
        if not first:  # never reached, or already at the top
            return None
        d_star = brentq(excess, scan[first], scan[first - 1], xtol=ROOT_XTOL * length, maxiter=200)
    except ParameterError:
        return None
    return _untwisted_refined(material, point, d_star, criterion, point.strengths.size - 1, d_min)


def _check_strengths(strengths, n_elements: int | None) -> tuple[np.ndarray, int]:
    """(strengths (M,) [Pa], n_elements = M - 1) checked: values > 0 (inf: a joint that may not break),
    one finite at least, as many as the mesh of n_elements has vertices (if given)."""
    out = np.array(strengths, dtype=float)
    if out.ndim != 1 or out.size < 3 or not np.all(out > 0.0) or not np.any(np.isfinite(out)):
        raise ParameterError("strengths must be critical stresses > 0 Pa, one per vertex (inf where a joint "
                             "may not break, at least one finite)")
    if n_elements is not None and int(n_elements) != out.size - 1:
        raise ParameterError(f"strengths must have n_elements + 1 = {int(n_elements) + 1} values, got {out.size}")
    return out, out.size - 1


def fracture_end_distance(material: Material, sigma_c: float | None = None, twist: float = 0.0,
                          criterion: str = "paper", n_elements: int | None = None,
                          d_min: float | None = None,
                          ladders: LoadingLadders | None = None,
                          strengths: np.ndarray | None = None, boundary=None) -> tuple[float, Equilibrium]:
    """(D [m], Equilibrium) where the peak stress first reaches sigma_c [Pa] (default material.critical_stress)
    on loading at twist Tw [rad] along the canonical loading ladder (taken from and kept in
    ladders, as loaded_equilibrium does), refined between its two steps about it; d_min [m]
    (default 0.05 L) is the smallest D searched. strengths: each vertex's own critical stress (M,)
    [Pa], drawn at the scale sigma_c (inf where a joint may not break, e.g. closer than lambda to an
    end): the first fracture is then where the stress first reaches a joint's own strength,
    max_i stress_i / strength_i = 1 (the weakest link), and the Equilibrium returned is the solved
    state nearest to that D (within 2e-10 L) where it is reached (max_i >= 1). boundary: the ends
    (as for equilibrium; default the hinged stages, for which alone the untwisted rod's fracture
    point is refined about the closed-form elastica's)."""
    twist = check_twist(twist)
    statics_boundary(boundary, twist)   # refused before any solve
    if sigma_c is None:
        if material.critical_stress is None:
            raise ParameterError("sigma_c must be given (> 0 Pa): the material has no critical_stress")
        sigma_c = material.critical_stress
    check_twist_below_yield(material, twist, sigma_c, criterion)
    d_min = 0.05 * material.length if d_min is None else d_min
    if strengths is None:
        point = _PeakStress(float(sigma_c))
        if twist == 0.0 and boundary is None:
            found = _untwisted_fracture(material, float(sigma_c), criterion, n_elements, d_min)
            if found is not None:
                return found.end_distance, found
    else:
        strengths, n_elements = _check_strengths(strengths, n_elements)
        point = _WeakestLink(float(sigma_c), strengths)
        if twist == 0.0 and boundary is None:
            found = _untwisted_weakest_link(material, point, criterion, float(d_min))
            if found is not None:
                return found.end_distance, found
    found = _ladder_fracture(material, point, twist, criterion, n_elements, float(d_min),
                             LoadingLadders(1) if ladders is None else ladders, boundary)
    return found.end_distance, found


def _ladder_fracture(material: Material, point: "_PeakStress | _WeakestLink", twist: float, criterion: str,
                     n_elements: int | None, d_min: float, ladders: LoadingLadders,
                     boundary=None) -> Equilibrium:
    """The equilibrium where point.excess first reaches 0 down the loading ladder (then d_min [m]
    itself), refined by brentq between the steps about it (where it is first reached in a snap,
    the snapped state)."""
    length = material.length
    sigma = point.sigma
    if not (math.isfinite(d_min) and 0.0 < d_min < NEARLY_STRAIGHT * length):
        raise ParameterError(f"d_min must be in (0, {NEARLY_STRAIGHT:g} L = {NEARLY_STRAIGHT * length:g} m), got {d_min!r}")
    solve = _solve_options(criterion, boundary)
    steps: list[Equilibrium] = []
    k = 0
    while True:
        if ladder_end_distance(length, k) > d_min:
            eq = ladders.step(material, twist, k, n_elements, criterion, boundary)
        else:
            eq = _next_step(material, twist, steps, d_min, solve)
        if point.excess(eq) >= 0.0:
            if not steps:
                raise ParameterError(
                    f"sigma_c must be > {point.scale(eq):.4g} Pa, {point.what} of the barely bent rod "
                    f"(D = {eq.end_distance:.6g} m, twist {twist:.4g} rad), or the rod breaks before it is "
                    f"bent; got {sigma:.4g} Pa")
            if eq.snapped:  # reached in the snap: no root to refine across the jump
                return eq
            return _refine_fracture(material, twist, point, eq, steps[-1], n_elements, solve)
        if eq.end_distance <= d_min:
            raise ParameterError(f"sigma_c must be <= {point.scale(eq):.6g} Pa, {point.what} at end_distance "
                                 f"= {eq.end_distance:g} m (d_min); got {sigma!r}")
        steps.append(eq)
        k += 1
