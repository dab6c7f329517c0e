"""Statics honours the boundary objects: Euler's buckling loads, the clamped elastica as pieces of the
pinned one, Greenhill's twisting moments of a clamped and of a pinned straight rod, the refusals,
`shape --ends`.

Greenhill's pinned ends: the end vertices held, the end edges free to tilt, the twist gripped by a
stage on each end edge (Pinned(twist_angle=0)), the twisting moment M = GJ Tw / L. The stage then
acts as Greenhill's moment along the fixed axis (x): the straight rod leaves where the Jacobian of
the force turns singular at (M / 2 EI)^2 + P / EI = (pi / L)^2. That load is not conservative and
the Jacobian not symmetric; its symmetric part stops being positive definite much earlier (about
4.9 EI / L), so lowest_eigenvalue takes the Jacobian's own eigenvalues.

The discrete clamp holds the whole end edge, so the clamped rod bends over L - h (h = L / N): its
closed forms are taken at that length (the discretisation error left is O(h^2)); pinned and hinged
ends hold a vertex and bend over L. Every tolerance is below the error of the other ends: hinges
instead of clamps miss Euler's load by a factor 4 and Greenhill's moment by 30 %.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rodbreak import cli
from rodbreak.model.boundary import Clamped, Free, Hinged, Pinned
from rodbreak.solvers.planar_elastica import solve_end_distance, solve_load
from rodbreak.errors import ParameterError
from rodbreak.model.material import spaghetti
from rodbreak.solvers.statics import boundary_conditions, equilibrium, lowest_eigenvalue, straight_equilibrium

MAT = spaghetti()
L, EI, GJ = MAT.length, MAT.bending_stiffness, MAT.twist_stiffness
CLAMPED = (Clamped("start"), Clamped("end"))
PINNED = (Pinned("start"), Pinned("end"))
GAPS = (1e-3, 2e-3)          # end shortenings 1 - D / L the buckling load is extrapolated from


def buckling_load(boundary, n_elements: int) -> float:
    """The end force [N] of the equilibrium path extrapolated (linearly in 1 - D / L) to the straight rod."""
    forces = [equilibrium(MAT, L * (1.0 - gap), n_elements=n_elements, boundary=boundary).end_force
              for gap in GAPS]
    return forces[0] - GAPS[0] * (forces[1] - forces[0]) / (GAPS[1] - GAPS[0])


@pytest.mark.parametrize("boundary", [PINNED, (Pinned("start"), Hinged("end")), None],
                         ids=["pinned", "pinned-hinged", "hinged"])
def test_euler_load_pinned_pinned(boundary):
    # measured: 5.0e-4 below pi^2 EI / L^2 at 40 elements, 1.2e-4 at 80 (O(h^2))
    assert buckling_load(boundary, 40) == pytest.approx(math.pi ** 2 * EI / L ** 2, rel=7e-4)


@pytest.mark.parametrize("n_elements, rel", [(40, 3e-3), (80, 7e-4)])
def test_euler_load_clamped_clamped(n_elements, rel):
    # measured: 2.1e-3 below 4 pi^2 EI / (L - h)^2 at 40 elements, 4.8e-4 at 80 (O(h^2))
    clamped_length = L - L / n_elements
    assert buckling_load(CLAMPED, n_elements) == pytest.approx(4 * math.pi ** 2 * EI / clamped_length ** 2, rel=rel)


@pytest.mark.parametrize("clamped_end", ["start", "end"])
def test_euler_load_clamped_free(clamped_end):
    """A dead load on the free end (load-controlled): the end shortening goes to zero at pi^2 EI / (4 l^2),
    l = L - h / 2 the discrete clamped length; the load extrapolated from two loads just above it."""
    n = 40
    length = L - 0.5 * L / n
    critical = math.pi ** 2 * EI / (4 * length ** 2)
    boundary = (Clamped(clamped_end), Free("end" if clamped_end == "start" else "start"))
    if clamped_end == "end":
        with pytest.raises(ParameterError, match="end_load"):   # the load acts on the last vertex
            equilibrium(MAT, 0.99 * L, n_elements=n, boundary=boundary, end_load=1.01 * critical)
        return
    points = []
    for factor in (1.002, 1.006):
        guess = 0.5 * solve_load(factor * critical, EI, 2 * length).end_distance
        eq = equilibrium(MAT, guess, n_elements=n, boundary=boundary, end_load=factor * critical)
        assert eq.stable and eq.end_force == pytest.approx(factor * critical, rel=1e-8)
        points.append((L - eq.end_distance, eq.end_force))
    (g1, p1), (g2, p2) = points
    # measured: 1.4e-4 below (4.4e-5 at 80 elements)
    assert p1 - g1 * (p2 - p1) / (g2 - g1) == pytest.approx(critical, rel=5e-4)


def test_clamped_free_below_euler_stays_straight():
    eq = equilibrium(MAT, 0.95 * L, n_elements=30, boundary=(Clamped("start"), Free("end")),
                     end_load=0.9 * math.pi ** 2 * EI / (4 * L ** 2))
    assert np.max(np.abs(eq.positions[:, 1:])) < 1e-9 * L


@pytest.mark.parametrize("n_elements, rel_force, rel_shape", [(40, 5e-3, 2e-3), (80, 1.5e-3, 6e-4)])
def test_clamped_elastica_is_the_pinned_one_of_half_the_length(n_elements, rel_force, rel_shape):
    """At D = 0.8 L the clamped rod (clamped over l = L - h, end distance D - h) carries the end force of
    the pinned elastica of length l / 2 at end distance (D - h) / 2, deflects twice its height and turns
    its curvature at l / 4 and 3 l / 4 (+ h / 2); measured at 40 elements: force 3.6e-3 above, deflection
    1.1e-3 below, inflections within 8e-6 L; at 80: 8.9e-4, 4.1e-4, 9e-7 L (O(h^2))."""
    h = L / n_elements
    d = 0.8 * L
    eq = equilibrium(MAT, d, n_elements=n_elements, boundary=CLAMPED)
    half = solve_end_distance(0.5 * (d - h), 0.5 * (L - h))
    assert eq.end_force == pytest.approx(half.end_force(EI), rel=rel_force)
    y = eq.positions[:, 1]
    assert np.max(np.abs(y)) == pytest.approx(2 * half.max_deflection, rel=rel_shape)
    edges = np.diff(eq.positions[:, :2], axis=0)
    turn = edges[:-1, 0] * edges[1:, 1] - edges[:-1, 1] * edges[1:, 0]   # signed turn at vertices 1 .. M-2
    s = eq.arc_length[1:-1]
    flips = np.flatnonzero(np.sign(turn[:-1]) != np.sign(turn[1:]))
    inflections = [s[k] - turn[k] * (s[k + 1] - s[k]) / (turn[k + 1] - turn[k]) for k in flips]
    expected = [0.5 * h + 0.25 * (L - h), 0.5 * h + 0.75 * (L - h)]
    assert np.allclose(inflections, expected, rtol=0.0, atol=5e-5 * L)
    pinned = equilibrium(MAT, d, n_elements=n_elements, boundary=PINNED)   # the wrong ends are far off
    assert abs(pinned.end_force / half.end_force(EI) - 1) > 0.5


def critical_twist_moment(boundary, n_elements: int, end_distance: float, bracket) -> tuple[float, float]:
    """(M_c [N m], the axial compression P [N] there) where the lowest eigenvalue of the straight twisted
    rod's constrained Hessian crosses zero, the twisting moment M = GJ Tw / L in bracket [N m]."""
    def lowest(moment: float) -> float:
        eq = straight_equilibrium(MAT, end_distance, moment * L / GJ, n_elements=n_elements, boundary=boundary)
        return lowest_eigenvalue(eq)

    moment = brentq(lowest, *bracket, xtol=1e-7 * bracket[1])
    eq = straight_equilibrium(MAT, end_distance, moment * L / GJ, n_elements=n_elements, boundary=boundary)
    assert eq.end_torque == pytest.approx(moment, rel=1e-12)
    return moment, eq.end_force


def greenhill_clamped(compression: float, length: float) -> float:
    """Greenhill's critical twisting moment [N m] of a rod clamped at both ends under axial compression P [N].

    Small deflections w = y + i z of the straight rod twisted by M, compressed by P: the moment balance
    EI w'' - i M w' + P w = a + b s (a, b from the end reactions), once differentiated twice
    EI w'''' - i M w''' + P w'' = 0, so w = c0 + c1 s + c2 e^(i k1 s) + c3 e^(i k2 s) with
    EI k^2 - M k - P = 0. The clamps w(0) = w'(0) = w(l) = w'(l) = 0 leave a non-zero w where the
    4 x 4 determinant vanishes; times e^(-i (k1 + k2) l / 2) it is imaginary, whose zero in M is
    taken. At P = 0 the roots k = 0 (triple) and M / EI give tan(M l / 2 EI) = M l / 2 EI, M l / EI =
    8.9868 (Greenhill 1883); P -> 0 tends to it, P = 4 pi^2 EI / l^2 has M = 0 (Euler's clamped load).
    """
    def determinant(moment: float) -> float:
        m, p = moment * length / EI, compression * length ** 2 / EI
        root = np.sqrt(complex(m * m + 4 * p))
        k1, k2 = 0.5 * (m + root), 0.5 * (m - root)
        rows = np.array([[1, 0, 1, 1], [0, 1, 1j * k1, 1j * k2],
                         [1, 1, np.exp(1j * k1), np.exp(1j * k2)],
                         [0, 1, 1j * k1 * np.exp(1j * k1), 1j * k2 * np.exp(1j * k2)]])
        return float((np.linalg.det(rows) * np.exp(-0.5j * (k1 + k2))).imag)

    return brentq(determinant, 7.0 * EI / length, 11.0 * EI / length, xtol=1e-14 * EI / length)


def test_greenhill_closed_form_limits():
    x = brentq(lambda v: math.tan(v) - v, 4.0, 4.6)            # tan x = x: 4.4934
    assert greenhill_clamped(1e-9 * EI / L ** 2, L) * L / EI == pytest.approx(2 * x, rel=1e-6)
    assert 2 * x == pytest.approx(8.9868, abs=1e-4)


@pytest.mark.parametrize("strain", [0.0, 1e-6, -1e-6], ids=["free", "compressed", "stretched"])
def test_greenhill_clamped(strain):
    """The straight clamped rod loses stability at Greenhill's moment over l = L - h (P = EA strain,
    about 0.46 EI / l^2 here); measured at 40 elements: 4.7e-3 above at P = 0 and under load
    (1.1e-3 at 80: O(h^2))."""
    n = 40
    length = L - L / n
    moment, compression = critical_twist_moment(CLAMPED, n, L * (1.0 - strain), (8.5 * EI / L, 9.8 * EI / L))
    if strain == 0.0:
        assert abs(compression) < 1e-9 * EI / L ** 2
        closed = 2 * brentq(lambda v: math.tan(v) - v, 4.0, 4.6) * EI / length
    else:
        assert compression * length ** 2 / EI == pytest.approx(0.46 * np.sign(strain), rel=0.05)
        closed = greenhill_clamped(compression, length)
    assert moment == pytest.approx(closed, rel=6e-3)
    if strain == 0.0:   # hinged ends (the default) have lost it well before
        hinged = straight_equilibrium(MAT, L, 0.75 * closed * L / GJ, n_elements=n)
        assert lowest_eigenvalue(hinged) < 0.0


PINNED_STAGES = (Pinned("start", twist_angle=0.0), Pinned("end", twist_angle=0.0))


def greenhill_pinned(compression: float, length: float) -> float:
    """Greenhill's critical moment [N m] along the fixed axis of a pinned rod under compression P [N]:
    EI w'' - i M w' + P w = 0 (no end reactions across the axis: both end moments lie along it),
    w = e^(i k s) with EI k^2 - M k - P = 0, w(0) = w(l) = 0 where k1 - k2 = 2 pi / l:
    (M / 2 EI)^2 + P / EI = (pi / l)^2."""
    return 2 * EI * math.sqrt((math.pi / length) ** 2 - compression / EI)


@pytest.mark.parametrize("strain", [0.0, 1e-6, -1e-6], ids=["free", "compressed", "stretched"])
def test_greenhill_pinned(strain):
    """The straight pinned rod with its twist gripped at the end edges leaves at Greenhill's axial-moment
    value over L; measured at 30 elements: 3.7e-3 above at P = 0 and under +-0.47 EI / L^2 (2.1e-3 at 40,
    5.1e-4 at 80: O(h^2))."""
    n = 30
    moment, compression = critical_twist_moment(PINNED_STAGES, n, L * (1.0 - strain), (5.8 * EI / L, 6.9 * EI / L))
    assert moment == pytest.approx(greenhill_pinned(compression, L), rel=5e-3)
    if strain != 0.0:
        assert compression * L ** 2 / EI == pytest.approx(0.47 * np.sign(strain), rel=0.05)


def test_pinned_stages_leave_a_bent_rod_free_to_turn_about_x():
    with pytest.raises(ParameterError, match="^boundary leaves the rod free to move as a rigid body"):
        equilibrium(MAT, 0.9 * L, n_elements=20, boundary=PINNED_STAGES)


def test_loading_path_between_clamps_follows_the_clamped_branch():
    from rodbreak.solvers.statics import loading_path

    path = loading_path(MAT, 0.0, end_distances=np.array([0.99, 0.9, 0.8]) * L, n_elements=30, boundary=CLAMPED)
    for eq in path.equilibria:
        fresh = equilibrium(MAT, eq.end_distance, n_elements=30, boundary=CLAMPED)
        assert eq.stable and eq.end_force == pytest.approx(fresh.end_force, rel=1e-7)
        assert np.allclose(eq.positions[[1, -2]], [[L / 30, 0, 0], [eq.end_distance - L / 30, 0, 0]], atol=1e-15)


def test_a_clamped_path_that_loses_its_planar_branch_snaps_under_the_clamps():
    """Between clamps the planar branch loses stability near D = 0.45 L (30 elements); the snap that
    follows runs under the same clamps (dynamics and the polishing Newton alike) to a stable state
    out of the plane, the clamped end edges still along x."""
    from rodbreak.solvers.statics import loading_path

    path = loading_path(MAT, 0.0, end_distances=np.linspace(0.9, 0.3, 13) * L, n_elements=30, boundary=CLAMPED)
    snapped = [eq for eq in path.equilibria if getattr(eq, "snapped", False)]
    assert len(snapped) == 1 and 0.4 * L < snapped[0].end_distance < 0.5 * L
    for eq in path.equilibria:
        assert eq.stable and lowest_eigenvalue(eq) > 0.0
        out_of_plane = float(np.max(np.abs(eq.positions[:, 2])))
        assert (out_of_plane > 0.02 * L) == (eq.end_distance < 0.475 * L), eq.end_distance
        assert np.allclose(eq.positions[[1, -2]], [[L / 30, 0, 0], [eq.end_distance - L / 30, 0, 0]], atol=1e-12)


def test_straight_then_bent_between_clamps():
    """The straight rod holds no coordinate against the turn about x, the bent one must (one problem each)."""
    straight = straight_equilibrium(MAT, 0.99 * L, 1.0, n_elements=20, boundary=CLAMPED)
    assert np.max(np.abs(straight.positions[:, 1:])) == 0.0 and not straight.stable
    bent = equilibrium(MAT, 0.99 * L, 1.0, n_elements=20, boundary=CLAMPED)
    assert bent.stable and np.max(np.abs(bent.positions[:, 1:])) > 0.01 * L
    assert lowest_eigenvalue(bent) > 1e-3       # no free turn about x left in its Hessian


def test_default_boundary_is_the_hinged_stages_bitwise():
    tw = 2.0
    default = equilibrium(MAT, 0.8 * L, tw, n_elements=30)
    given = equilibrium(MAT, 0.8 * L, tw, n_elements=30,
                        boundary=(Hinged("start", twist_angle=0.0), Hinged("end", twist_angle=0.0)))
    assert np.array_equal(default.positions, given.positions)
    assert np.array_equal(default.rod.twist, given.rod.twist)
    assert default.end_force == given.end_force and default.boundary == given.boundary == boundary_conditions(tw)


def test_clamped_twisted_equilibrium_holds_its_clamps():
    eq = equilibrium(MAT, 0.8 * L, 3.0, n_elements=30, boundary=CLAMPED)
    h = L / 30
    assert np.allclose(eq.positions[[0, 1, -2, -1]], [[0, 0, 0], [h, 0, 0], [0.8 * L - h, 0, 0], [0.8 * L, 0, 0]],
                       atol=1e-15)
    assert eq.end_torque == pytest.approx(GJ * eq.twist_density[0], rel=1e-12)
    assert eq.boundary[1].twist_angle == 3.0 and eq.residual <= eq.tolerance


@pytest.mark.parametrize("boundary, fragment", [
    ((Free("start"), Free("end")), "rigid body"),
    ((Pinned("start"), Free("end")), "rigid body"),
    ((Hinged("start"), Free("end")), "rigid body"),
    ((Pinned("start", velocity=(1.0, 0.0, 0.0)), Pinned("end")), "velocity must be 0"),
    ((Clamped("start", twist_rate=1.0), Clamped("end")), "twist_rate must be 0"),
    ((Hinged("start", axis=(0.0, 1.0, 1.0)), Hinged("end")), "x, y or z only"),
    ("clamped", "tuple of boundary conditions"),
])
def test_refused_boundaries(boundary, fragment):
    with pytest.raises(ParameterError, match="^boundary") as error:
        equilibrium(MAT, 0.8 * L, n_elements=20, boundary=boundary)
    assert fragment in str(error.value) and "\n" not in str(error.value)


def test_twist_needs_a_stage_at_the_end():
    with pytest.raises(ParameterError, match="^boundary must grip the twist"):
        equilibrium(MAT, 0.8 * L, 1.0, n_elements=20, boundary=PINNED)
    with pytest.raises(ParameterError, match="^end_load"):
        equilibrium(MAT, 0.8 * L, n_elements=20, boundary=CLAMPED, end_load=1.0)


@pytest.fixture
def shape_cli(capfd):
    """shape_cli(*args) -> (exit code, stdout, stderr) of `rodbreak shape args...` in this process."""
    def call(*args):
        capfd.readouterr()
        try:
            code = cli.main(["shape", *map(str, args)])
        except SystemExit as exc:
            code = exc.code
        out, err = capfd.readouterr()
        return (0 if code is None else code), out, err
    return call


def test_shape_ends(shape_cli):
    runs = {}
    for ends in ("hinged", "clamped", "pinned"):
        code, out, err = shape_cli("--end-distance", "23.5cm", "--twist", "0deg", "--elements", "20",
                                   "--ends", ends, "--json")
        assert code == 0, err
        runs[ends] = json.loads(out)
        assert runs[ends]["ends"] == ends
    assert runs["pinned"]["end_force_n"] == pytest.approx(runs["hinged"]["end_force_n"], rel=1e-9)
    assert runs["clamped"]["end_force_n"] > 3.5 * runs["hinged"]["end_force_n"]


@pytest.mark.parametrize("args, fragment", [(("--ends", "glued"), "--ends must be one of hinged, clamped, pinned"),
                                            (("--ends", "pinned", "--twist", "90deg"), "--twist must be 0")])
def test_shape_ends_refused(shape_cli, args, fragment):
    code, _, err = shape_cli("--end-distance", "18cm", "--elements", "20", *args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("rodbreak: error: ") and fragment in lines[0], lines


@pytest.mark.slow
def test_refinement_halves_the_mesh_quarters_the_errors():
    """O(h^2) from 40 to 80 elements for the clamped Euler load (over L - h) and both Greenhill moments."""
    def errors(n: int) -> list[float]:
        clamped = buckling_load(CLAMPED, n) / (4 * math.pi ** 2 * EI / (L - L / n) ** 2) - 1
        twisted, _ = critical_twist_moment(CLAMPED, n, L, (8.5 * EI / L, 9.8 * EI / L))
        greenhill = twisted * (L - L / n) / EI / (2 * brentq(lambda v: math.tan(v) - v, 4.0, 4.6)) - 1
        pinned, compression = critical_twist_moment(PINNED_STAGES, n, L, (5.8 * EI / L, 6.9 * EI / L))
        return [clamped, greenhill, pinned / greenhill_pinned(compression, L) - 1]

    for coarse, fine in zip(errors(40), errors(80)):
        assert 3.5 < coarse / fine < 4.6, (coarse, fine)
