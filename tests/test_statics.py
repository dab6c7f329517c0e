"""Quasi-static equilibria (statics.py): elastica limit, twist, errors, and rest under dynamics."""

import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.model import fracture
from rodbreak.solvers import statics
from rodbreak.solvers.dynamics import elastic_state
from rodbreak.solvers.planar_elastica import solve_end_distance, solve_max_curvature
from rodbreak.errors import ParameterError
from rodbreak.solvers.statics import StaticsError

MAT = rb.spaghetti()
L = MAT.length
EI = MAT.bending_stiffness
E, MU, R = MAT.youngs_modulus, MAT.shear_modulus, MAT.radius


def free_residual(eq):
    """Largest force [N] and torque [N m] on the free DOFs, straight from kernels.internal_forces."""
    force, torque, _ = elastic_state(eq.rod, eq.boundary)
    force = force.copy()
    force[[0, -1]] = 0.0
    force[[1, -2], 2] = 0.0
    return np.max(np.abs(force)), np.max(np.abs(torque))


# --- zero twist: the discrete rod against the closed-form elastica -------------------------

@pytest.mark.parametrize("ratio", [0.95, 0.9, 0.8, 0.75, 0.7, 0.6])
def test_zero_twist_matches_elastica(ratio):
    """Elastica closed forms kappa_max L = 4 k K(m), P = 4 K^2 EI / L^2: README: kappa_max within 0.04 % at 50 elements."""
    eq = statics.equilibrium(MAT, ratio * L, 0.0, n_elements=50)
    el = solve_end_distance(ratio * L, L)
    k, kk = math.sqrt(el.m), el.quarter_period
    assert eq.kappa_max * L == pytest.approx(4 * k * kk, rel=4e-4)
    assert eq.end_force == pytest.approx(4 * kk ** 2 * EI / L ** 2, rel=3e-3)  # 1.6e-3 at D = 0.6 L
    assert eq.energy == pytest.approx(el.energy(EI), rel=1.2e-3)                # 6e-4 at D = 0.6 L
    assert eq.peak_index == 25 and eq.out_of_plane == 0.0 and eq.stable
    # stress is pure bending, Eq. 2 with zero twist
    assert eq.peak_stress == pytest.approx(E * R * eq.kappa_max / 2, rel=1e-12)
    assert eq.residual <= 1e-7 and eq.converged


def test_shape_follows_the_elastica():
    eq = statics.equilibrium(MAT, 0.7 * L)
    x, y, _, kappa = solve_end_distance(0.7 * L, L).shape(eq.arc_length)
    assert np.max(np.abs(eq.positions[:, 0] - x)) < 1e-4 * L   # 4e-5 L at 50 elements
    assert np.max(np.abs(eq.positions[:, 1] - y)) < 1e-4 * L
    assert np.max(np.abs(eq.curvature[1:-1] - kappa[1:-1])) < 6e-4 * np.max(kappa)  # 4e-4


def test_convergence_with_elements_is_second_order():
    """Refining 50 -> 400 elements: kappa_max and the end force approach the elastica at second order
    (error / 4 per halving of h, > 3 allowed) until the rod's own extensibility (axial strain ~ 2e-5)
    is all that separates kappa_max from the inextensible closed form; within 0.04 % at every level."""
    el = solve_end_distance(0.75 * L, L)
    levels = [statics.equilibrium(MAT, 0.75 * L, n_elements=n) for n in (50, 100, 200, 400)]
    inextensible = [abs(eq.kappa_max / el.kappa_max - 1) for eq in levels]
    assert max(inextensible) < 4e-4 and all(a > b for a, b in zip(inextensible, inextensible[1:])), inextensible
    extensible = [abs(eq.kappa_max / extensible_elastica_kappa(eq) - 1) for eq in levels]
    assert all(a > 3 * b for a, b in zip(extensible[:3], extensible[1:3])), extensible
    assert all(a > b for a, b in zip(extensible, extensible[1:])), extensible
    force = [abs(eq.end_force / el.end_force(EI) - 1) for eq in levels]
    assert all(a > 3 * b for a, b in zip(force[:3], force[1:3])), force


def test_residual_is_tiny_in_the_kernel_forces():
    for tw in (0.0, math.radians(270)):
        eq = statics.equilibrium(MAT, 0.18, tw)
        force, torque = free_residual(eq)
        assert force < 1e-7 * EI / L ** 2 and torque < 1e-7 * EI / L
        assert eq.residual <= statics.ROUNDOFF_MARGIN * statics.roundoff_residual(MAT, 50)


def test_end_reactions_balance():
    eq = statics.equilibrium(MAT, 0.18, math.radians(200))
    force, _, _ = elastic_state(eq.rod, eq.boundary)
    # the rod pushes outwards on both supports with the same compressive load
    assert force[0, 0] == pytest.approx(-eq.end_force, rel=1e-9)
    assert force[-1, 0] == pytest.approx(eq.end_force, rel=1e-9)
    assert np.allclose(force.sum(axis=0), 0.0, atol=1e-9)


# --- twist ---------------------------------------------------------------------------------

TWISTS_DEG = [0, 60, 120, 180, 240, 300, 330]


@pytest.fixture(scope="module")
def twisted_series():
    out, previous = [], None
    for deg in TWISTS_DEG:
        previous = statics.equilibrium(MAT, 0.18, math.radians(deg), initial=previous)
        out.append(previous)
    return out


def test_peak_stress_grows_with_twist_as_eq2_predicts(twisted_series):
    """Eq. 2 at the curvature maximum with the rod's uniform twist density (exact), and with the paper's
    steady-state Tw / L (the density is up to 1.3 % lower, see below: stress within 0.6 %)."""
    peaks = [eq.peak_stress for eq in twisted_series]
    assert all(a < b for a, b in zip(peaks, peaks[1:]))
    for deg, eq in zip(TWISTS_DEG, twisted_series):
        density = eq.twist_density.mean()
        exact = R * math.sqrt(E ** 2 * eq.kappa_max ** 2 / 4 + MU ** 2 * density ** 2 / 2)
        assert eq.peak_stress == pytest.approx(exact, rel=1e-12), deg
        steady = R * math.sqrt(E ** 2 * eq.kappa_max ** 2 / 4 + MU ** 2 * (math.radians(deg) / L) ** 2 / 2)
        assert eq.peak_stress == pytest.approx(steady, rel=6e-3), deg
        assert eq.stable and eq.residual < 1e-7


def test_twist_density_is_uniform_and_about_tw_over_l(twisted_series):
    # an isotropic rod in equilibrium carries a constant twisting moment GJ theta'
    for deg, eq in zip(TWISTS_DEG[1:], twisted_series[1:]):
        density = math.radians(deg) / L
        td = eq.twist_density
        assert np.ptp(td) < 1e-6 * density
        # slightly below Tw / L: the non-planar centre line takes part of the imposed rotation
        assert 0.985 * density < td.mean() < density  # 0.9875 at 330 deg
        assert eq.end_torque == pytest.approx(MAT.twist_stiffness * td.mean(), rel=1e-9)


def test_twisted_equilibrium_leaves_the_plane(twisted_series):
    planar, *twisted = twisted_series
    assert planar.out_of_plane == 0.0
    z = [eq.out_of_plane for eq in twisted]
    assert all(a < b for a, b in zip(z, z[1:])) and z[-1] > 1e-3  # millimetres out of plane
    # symmetric under the half turn about the y axis through the midpoint: z odd, y even
    eq = twisted[3]
    assert np.allclose(eq.positions[:, 2], -eq.positions[::-1, 2], atol=1e-12)
    assert np.allclose(eq.positions[:, 1], eq.positions[::-1, 1], atol=1e-12)
    # the opposite twist gives the mirror image z -> -z
    mirror = statics.equilibrium(MAT, 0.18, -eq.twist)
    assert np.allclose(mirror.positions[:, 2], -eq.positions[:, 2], atol=1e-12)
    assert mirror.kappa_max == pytest.approx(eq.kappa_max, rel=1e-12)


def test_planar_state_is_stable_without_twist():
    # started out of plane, the untwisted rod returns to the plane
    start = statics.equilibrium(MAT, 0.18)
    rod = start.rod.copy()
    rod.positions[2:-2, 2] += 2e-3 * np.sin(np.pi * start.arc_length[2:-2] / L)
    rod.update_frames()
    eq = statics.equilibrium(MAT, 0.18, initial=rod)
    assert eq.out_of_plane < 1e-12
    assert eq.kappa_max == pytest.approx(start.kappa_max, rel=1e-9)


def test_continuation_in_twist_and_from_straight_agree():
    tw = math.radians(270)
    direct = statics.equilibrium(MAT, 0.2, tw)
    from_untwisted = statics.equilibrium(MAT, 0.2, tw, initial=statics.equilibrium(MAT, 0.2))
    from_straight = statics.equilibrium(MAT, 0.2, tw, initial=rb.Rod.straight(MAT))
    for eq in (from_untwisted, from_straight):
        assert np.max(np.abs(eq.positions - direct.positions)) < 1e-9 * L
        assert eq.kappa_max == pytest.approx(direct.kappa_max, rel=1e-7)


def test_solver_leaves_the_straight_saddle(monkeypatch):
    # from a slightly bumped straight rod Newton first lands on the straight compressed twisted
    # rod (a saddle); the stability check must step off it to the buckled minimum
    escapes = []
    original = statics.newton._escape_step
    monkeypatch.setattr(statics.newton, "_escape_step", lambda *a: escapes.append(1) or original(*a))
    s = np.linspace(0.0, L, 51)
    pos = np.stack([s, 1e-3 * L * np.sin(np.pi * s / L), 0 * s], axis=1)
    eq = statics.equilibrium(MAT, 0.9 * L, math.radians(270), initial=rb.Rod.from_centerline(MAT, pos),
                             max_iter=400)
    reference = statics.equilibrium(MAT, 0.9 * L, math.radians(270))
    assert escapes and eq.stable and reference.stable
    assert eq.kappa_max == pytest.approx(reference.kappa_max, rel=1e-7)


def test_nearby_start_converges_in_few_iterations():
    near = statics.equilibrium(MAT, 0.181, math.radians(270))
    eq = statics.equilibrium(MAT, 0.18, math.radians(270), initial=near)
    assert eq.iterations <= 5


# --- the rod stays at rest under the dynamics ---------------------------------------------

@pytest.mark.parametrize("deg", [0, 270])
def test_dynamics_started_from_equilibrium_stays_at_rest(deg):
    eq = statics.equilibrium(MAT, 0.18, math.radians(deg))
    run = rb.simulate(eq.rod, eq.boundary, n_steps=300, dt=1e-6)
    kinetic = run.energy("kinetic")
    assert np.max(kinetic) < 1e-18 * run.energy("elastic")[0]
    assert np.max(np.abs(run.positions - eq.positions)) < 1e-12
    # control: a slightly wrong shape does move (so the check above can fail)
    wrong = eq.rod.copy()
    wrong.positions[1:-1, 1] *= 1.0 + 1e-5
    wrong.update_frames()
    moved = rb.simulate(wrong, eq.boundary, n_steps=300, dt=1e-6)
    assert np.max(moved.energy("kinetic")) > 1e6 * np.max(kinetic) + 1e-12


# --- loading paths and fracture ------------------------------------------------------------

def test_loading_path_refines_to_the_critical_stress():
    sigma = 19e6
    path = statics.loading_path(MAT, 0.0, stop_at_stress=sigma)
    d = path.end_distance
    assert np.all(np.diff(d) < 0) and d[0] == pytest.approx(0.999 * L)
    for values in (path.kappa_max, path.peak_stress, path.energy, path.end_force):
        assert np.all(np.diff(values) > 0)
    assert np.all(path.peak_stress[:-1] < sigma)
    assert path.fracture is path.equilibria[-1]
    assert path.fracture.peak_stress == pytest.approx(sigma, rel=1e-9)
    # against the elastica: kappa_c = 2 sigma / (E r), Eq. 2 at zero twist
    # kappa_max within 0.04 % (README) moves D there by 0.026 %
    el = solve_max_curvature(2 * sigma / (E * R), L)
    assert path.fracture_end_distance == pytest.approx(el.end_distance, rel=2.6e-4)


def test_loading_path_without_stop_and_explicit_distances():
    d = np.array([0.23, 0.22, 0.2])
    path = statics.loading_path(MAT, math.radians(90), end_distances=d)
    assert np.array_equal(path.end_distance, d) and path.fracture is None
    assert path.fracture_end_distance is None
    assert statics.loading_path(MAT, end_distances=3, d_min=0.2).end_distance.shape == (3,)


def test_fracture_end_distance_and_critical_curvature():
    tw = math.radians(270)
    d, eq = statics.fracture_end_distance(MAT, twist=tw)
    assert eq.peak_stress == pytest.approx(MAT.critical_stress, rel=1e-9)
    assert eq.end_distance == d and 0.0 < d < L
    kappa = statics.critical_curvature_at(MAT, d, tw)
    assert kappa == pytest.approx(eq.kappa_max, rel=1e-7)
    # Eq. 3 with the rod's uniform twist density gives the critical curvature exactly; with the
    # steady-state Tw / L (about 0.4 % more twist density here) nearly
    assert kappa == pytest.approx(fracture.critical_curvature(None, eq.twist_density.mean(), MAT), rel=1e-9)
    assert kappa == pytest.approx(fracture.critical_curvature(None, tw / L, MAT), rel=1e-2)
    # more twist: fracture earlier (larger D, lower curvature), as in the experiments
    d0, eq0 = statics.fracture_end_distance(MAT, 19e6, 0.0)
    assert d0 < d and eq0.kappa_max > eq.kappa_max


def test_criterion_is_selectable():
    eq = statics.equilibrium(MAT, 0.18, math.radians(180), criterion="von_mises")
    assert eq.criterion == "von_mises"
    assert np.allclose(eq.stress, fracture.stress_profile(eq.curvature, eq.twist_density, MAT, "von_mises"))
    assert np.all(eq.stress_profile("paper") <= eq.stress)


# --- errors --------------------------------------------------------------------------------

def test_not_converged_raises():
    with pytest.raises(StaticsError, match="max_iter"):
        statics.equilibrium(MAT, 0.18, max_iter=1)
    assert issubclass(StaticsError, RuntimeError)


@pytest.mark.parametrize("d", [L, 1.2 * L, 0.0, -0.01, float("nan")])
def test_end_distance_out_of_range(d):
    with pytest.raises(ParameterError, match=r"end_distance must be in \(0, L"):
        statics.equilibrium(MAT, d)


def test_twist_past_yield():
    limit = fracture.yield_twist_density(None, MAT) * L  # about 361 deg for spaghetti
    assert math.degrees(limit) == pytest.approx(361, abs=2)
    with pytest.raises(ParameterError, match="twist must be in"):
        statics.fracture_end_distance(MAT, twist=1.01 * limit)
    with pytest.raises(ParameterError, match="twist must be in"):
        statics.loading_path(MAT, -1.01 * limit, stop_at_stress=MAT.critical_stress)
    with pytest.raises(ParameterError, match="twist"):
        statics.equilibrium(MAT, 0.18, float("inf"))


def test_other_bad_input():
    with pytest.raises(ParameterError, match="n_elements"):
        statics.equilibrium(MAT, 0.18, n_elements=1)
    with pytest.raises(ParameterError, match="tol"):
        statics.equilibrium(MAT, 0.18, tol=0.0)
    with pytest.raises(ParameterError, match="initial"):
        statics.equilibrium(MAT, 0.18, initial="straight")
    with pytest.raises(ParameterError, match="end_distances"):
        statics.loading_path(MAT, end_distances=[0.2, 0.21])
    with pytest.raises(ParameterError, match="d_min"):
        statics.loading_path(MAT, d_min=0.0)
    with pytest.raises(ParameterError, match="sigma_c"):
        statics.fracture_end_distance(MAT, sigma_c=1e9, d_min=0.2)


def test_end_distance_derivative_matches_finite_differences():
    eq = statics.equilibrium(MAT, 0.18, math.radians(270))
    dx, dtheta = statics.end_distance_derivative(eq)
    delta = 1e-5 * L
    plus = statics.equilibrium(MAT, 0.18 + delta, eq.twist, initial=eq)
    minus = statics.equilibrium(MAT, 0.18 - delta, eq.twist, initial=eq)
    fd = (plus.positions - minus.positions) / (2 * delta)
    assert np.max(np.abs(fd - dx)) < 1e-6 * np.max(np.abs(dx))
    assert np.max(np.abs((plus.rod.twist - minus.rod.twist) / (2 * delta) - dtheta)) < 1e-5 * np.max(np.abs(dtheta))
    assert dx[-1, 0] == 1.0 and np.all(dx[0] == 0.0)


def test_loaded_equilibrium_follows_the_loading_history():
    # at 360 degrees the twisted rod holds two stable shapes at one D; twisting nearly straight and
    # then bending (the experiment) stays on the near-planar branch until it is lost, then snaps
    from rodbreak.solvers.statics import equilibrium, loaded_equilibrium, loading_path

    mat = rb.spaghetti()
    tw = 2 * np.pi
    on_branch = loaded_equilibrium(mat, 0.2, tw)
    fine = loading_path(mat, tw, end_distances=64, d_min=0.2).equilibria[-1]
    assert on_branch.stable and on_branch.out_of_plane < 0.01
    np.testing.assert_allclose(on_branch.kappa_max, fine.kappa_max, rtol=1e-6)
    snapped = loaded_equilibrium(mat, 0.17, tw)
    assert snapped.stable and snapped.out_of_plane > 0.03
    assert snapped.kappa_max > on_branch.kappa_max
    flat = loaded_equilibrium(mat, 0.2, 0.0)
    np.testing.assert_allclose(flat.kappa_max, equilibrium(mat, 0.2, 0.0).kappa_max, rtol=1e-12)


# --- fine meshes: convergence at the float64 floor -----------------------------------------

def extensible_elastica_kappa(eq):
    """kappa_max [1/m] of the closed-form elastica corrected to first order for the real EA.

    The discrete rod is extensible: under the end load its centre line is shorter by the axial
    strain (about -P / EA ~ -2e-5 here). With a uniform strain e (taken as the mean, sum |e_j| / L
    - 1) the extensible elastica at end distance D is the inextensible one of length
    L' = (1 + e) L in the deformed arc length s, and the discrete curvature 2 |kb| / l_i is per
    rest length S, ds / dS = 1 + e: kappa = (1 + e) kappa_elastica(D, L')."""
    strain = eq.rod.edge_lengths.sum() / L - 1.0
    return (1.0 + strain) * solve_end_distance(eq.end_distance, (1.0 + strain) * L).kappa_max


@pytest.mark.parametrize("n", [400, 2000])
@pytest.mark.parametrize("d", [0.18, 0.12])
def test_fine_mesh_matches_the_extensible_elastica(n, d):
    # at N >= 1500 the bending forces' rounding floor (~ 2 eps N^3 in units of EI / L^2, 4e-6 at
    # N = 2000) lies above the old stretch-only floor, and Newton used to bounce there for
    # max_iter iterations; now it stops once the Newton correction is below STEP_TOL
    eq = statics.equilibrium(MAT, d, 0.0, n_elements=n)
    assert eq.stable and eq.converged and eq.iterations <= 6
    assert eq.residual <= eq.tolerance
    assert eq.tolerance <= max(statics.ROUNDOFF_MARGIN * statics.roundoff_residual(MAT, n),
                               20 * np.finfo(float).eps * n ** 3)
    corrected = extensible_elastica_kappa(eq)
    assert eq.kappa_max == pytest.approx(corrected, rel=1e-3)      # the brief's 0.1 %
    assert eq.kappa_max == pytest.approx(corrected, rel=2e-5)      # in fact: 3e-6 / 7e-6 at N = 2000
    # the correction is real: the inextensible elastica is off by about the axial strain
    inextensible = solve_end_distance(d, L).kappa_max
    assert abs(eq.kappa_max / inextensible - 1) > abs(eq.kappa_max / corrected - 1)


def test_fine_mesh_residual_sits_at_the_rounding_floor():
    eq = statics.equilibrium(MAT, 0.18, 0.0, n_elements=2000)
    # unreachable under the old bound (stretch floor only) ...
    assert eq.residual > statics.ROUNDOFF_MARGIN * statics.roundoff_residual(MAT, 2000)
    # ... but at the float64 floor of the force sum, and the kernel forces are that small
    force, torque = free_residual(eq)
    assert force <= eq.tolerance * EI / L ** 2 and torque <= eq.tolerance * EI / L
    # one more Newton solve from the result moves nothing beyond the rounding
    again = statics.equilibrium(MAT, 0.18, 0.0, initial=eq)
    assert again.iterations <= 2
    assert np.max(np.abs(again.positions - eq.positions)) < 1e-12 * L


@pytest.mark.parametrize("n", [1000, 2000])
@pytest.mark.parametrize("deg", [180, 300])
def test_fine_mesh_twisted_equilibria_converge(n, deg):
    eq = statics.equilibrium(MAT, 0.18, math.radians(deg), n_elements=n)
    assert eq.stable and eq.residual <= eq.tolerance and eq.iterations <= 12
    coarse = statics.equilibrium(MAT, 0.18, math.radians(deg), n_elements=400)
    assert eq.kappa_max == pytest.approx(coarse.kappa_max, rel=1e-3)          # 6e-4 at 300 deg
    assert eq.out_of_plane == pytest.approx(coarse.out_of_plane, rel=1.5e-2)  # 1.1e-2


@pytest.mark.parametrize("n", [50, 2000])
def test_continuation_steps_take_few_iterations(n):
    # the predictor is linear in sqrt(1 - D / L) (about linear in the buckling amplitude); the
    # old one (the shape scaled in x, then linear in D) needed 15 (N = 400), 176 (N = 1000)
    # and more than 300 (N = 2000) iterations for the second step
    path = statics.loading_path(MAT, math.radians(300), end_distances=16, d_min=0.12, n_elements=n)
    assert np.all(path.iterations[1:] <= 8), path.iterations
    assert path.iterations[0] <= 10
    assert all(eq.stable and not eq.snapped and eq.residual <= eq.tolerance for eq in path.equilibria)
    el = solve_end_distance(0.12, L)
    assert path.kappa_max[-1] > el.kappa_max   # twist adds curvature (about 11 % here)


def test_fine_mesh_loaded_equilibrium_and_fracture():
    tw = math.radians(180)
    eq = statics.loaded_equilibrium(MAT, 0.15, tw, n_elements=1000)
    assert eq.stable and not eq.snapped and eq.residual <= eq.tolerance
    d, fr = statics.fracture_end_distance(MAT, twist=tw, n_elements=1000)
    assert fr.peak_stress == pytest.approx(MAT.critical_stress, rel=1e-9)
    d50, _ = statics.fracture_end_distance(MAT, twist=tw)
    assert d == pytest.approx(d50, rel=1e-3)  # 7e-4


# --- loss of stability on the loading path: the snap ---------------------------------------

def reduced_hessian_is_positive_definite(eq):
    """Smallest eigenvalue of the symmetric part of the Hessian over the free DOFs, positions in
    L and energies in EI / L, from hessian.hessian (independent of the solver's own check)."""
    from rodbreak.solvers.statics.hessian import band_to_dense, hessian

    h = band_to_dense(hessian(eq.rod, eq.boundary))
    free = np.setdiff1d(np.arange(h.shape[0]), statics.fixed_dofs(eq.rod.n_vertices))
    scale = np.where(np.arange(h.shape[0]) % 4 == 3, 1.0, L)
    h = (h * np.outer(scale, scale) / (EI / L))[np.ix_(free, free)]
    return np.linalg.eigvalsh(0.5 * (h + h.T))[0]


@pytest.mark.parametrize("d", [pytest.param(0.16, marks=pytest.mark.slow), 0.164,
                               pytest.param(0.168, marks=pytest.mark.slow)])  # one in the default set
def test_loaded_equilibrium_follows_the_snap_past_a_loss_of_stability(d):
    # at 355 deg the near-planar branch loses stability at D = 16.9 cm (N = 50): the softest
    # eigenvalue of the Hessian goes through zero; past it Newton either fails or lands on the
    # unstable continuation, and the old solver raised StaticsError here
    tw = math.radians(355)
    eq = statics.loaded_equilibrium(MAT, d, tw, n_elements=50)
    assert eq.snapped and eq.stable and eq.converged
    assert eq.residual <= eq.tolerance <= statics.ROUNDOFF_MARGIN * statics.roundoff_residual(MAT, 50)
    force, torque = free_residual(eq)
    assert force < 1e-7 * EI / L ** 2 and torque < 1e-7 * EI / L
    assert reduced_hessian_is_positive_definite(eq) > 1e-4
    # the rod snapped out of the plane, to a more curved shape than the last stable one
    before = statics.loaded_equilibrium(MAT, 0.17, tw, n_elements=50)
    assert before.stable and not before.snapped and before.out_of_plane < 0.01
    assert eq.out_of_plane > 0.05 and eq.kappa_max > before.kappa_max
    # and it is at rest: dynamics started from it does not move
    run = rb.simulate(eq.rod, eq.boundary, n_steps=300, dt=1e-6)
    assert np.max(run.energy("kinetic")) < 1e-18 * run.energy("elastic")[0]


@pytest.mark.slow  # 4 s of continuation; the ladder tests cover branches in the default set
def test_loading_path_continues_on_the_new_branch():
    # the snapped branch itself loses stability near D = 16.1 cm (N = 50) and the rod snaps again;
    # between the snaps the path follows the branch by continuation
    tw = math.radians(355)
    path = statics.loading_path(MAT, tw, end_distances=np.array([0.18, 0.172, 0.165, 0.16, 0.155]))
    assert [eq.snapped for eq in path.equilibria] == [False, False, True, True, False]
    assert all(eq.stable and eq.residual <= eq.tolerance for eq in path.equilibria)
    assert np.all(path.iterations <= statics.CONTINUATION_MAX_ITER)
    z = [eq.out_of_plane for eq in path.equilibria]
    assert max(z[:2]) < 0.01 and min(z[2:]) > 0.05
    assert np.all(np.diff(path.kappa_max) > 0)
    # a finer path: continuation to 16.2 cm on the first snapped branch, its snap at 15.8 cm
    finer = statics.loading_path(MAT, tw, end_distances=np.array([0.18, 0.172, 0.165, 0.162, 0.158, 0.155]))
    assert [eq.snapped for eq in finer.equilibria] == [False, False, True, False, True, False]
    # the loading history, not the grid, decides: both paths end in the same state
    assert finer.energy[-1] == pytest.approx(path.energy[-1], rel=1e-9)
    assert finer.kappa_max[-1] == pytest.approx(path.kappa_max[-1], rel=1e-6)
    alone = statics.loaded_equilibrium(MAT, 0.16, tw, n_elements=50)
    assert path.equilibria[3].energy == pytest.approx(alone.energy, rel=1e-9)


def test_implicit_snap_of_fine_meshes_finds_the_same_state(monkeypatch):
    # meshes above SNAP_EXPLICIT_ELEMENTS integrate the snap implicitly (the explicit step ~ h^2
    # would take hours at N = 2000); at N = 50 both land on the same equilibrium
    tw = math.radians(355)
    explicit = statics.loaded_equilibrium(MAT, 0.16, tw, n_elements=50)
    monkeypatch.setattr(statics.snap, "SNAP_EXPLICIT_ELEMENTS", 0)
    implicit = statics.loaded_equilibrium(MAT, 0.16, tw, n_elements=50)
    assert implicit.snapped and implicit.stable
    assert implicit.kappa_max == pytest.approx(explicit.kappa_max, rel=1e-6)
    assert implicit.energy == pytest.approx(explicit.energy, rel=1e-9)
    assert _distance_up_to_symmetry(implicit.positions, explicit.positions, 0.16) < 1e-6 * L


def _distance_up_to_symmetry(a: np.ndarray, b: np.ndarray, end_distance: float) -> float:
    """Largest vertex distance [m] between centre lines a and b (M, 3) under the best of the
    hinged rod's symmetries: the identity, a half turn about the end-to-end (x) axis, and half
    turns about the y or z axis through the centre, which swap the ends."""
    centre = np.array([0.5 * end_distance, 0.0, 0.0])
    twins = [b, (b - centre) * [1, -1, -1] + centre, ((b - centre) * [-1, 1, -1] + centre)[::-1],
             ((b - centre) * [-1, -1, 1] + centre)[::-1]]
    return min(float(np.max(np.abs(a - twin))) for twin in twins)


def test_direct_equilibrium_follows_the_snap_from_a_saddle():
    # from the elastica start Newton lands on the unstable branch; stepping off it along the
    # softest mode used to end in a stalled search (StaticsError), now the snap is followed
    eq = statics.equilibrium(MAT, 0.1677, math.radians(355))
    assert eq.stable and eq.snapped and eq.residual <= eq.tolerance
    assert reduced_hessian_is_positive_definite(eq) > 0.0


def test_loading_ladders_change_speed_not_results(monkeypatch):
    # a later end distance of the same twist takes the kept ladder steps and solves only its own
    tw = math.radians(340)
    ladders = statics.LoadingLadders()
    statics.loaded_equilibrium(MAT, 0.17, tw, n_elements=50, ladders=ladders)
    calls = []
    real_next_step = statics.paths._next_step
    monkeypatch.setattr(statics.paths, "_next_step", lambda *a, **k: calls.append(a[3]) or real_next_step(*a, **k))
    kept = statics.loaded_equilibrium(MAT, 0.20, tw, n_elements=50, ladders=ladders)
    assert calls == [0.20]
    monkeypatch.setattr(statics.paths, "_next_step", real_next_step)
    fresh = statics.loaded_equilibrium(MAT, 0.20, tw, n_elements=50)
    assert np.array_equal(kept.positions, fresh.positions) and kept.energy == fresh.energy


@pytest.mark.parametrize("twist_deg, end_distance", [
    (300.0, 0.16), (355.0, 0.20), (355.0, 0.23), pytest.param(355.0, 0.16, marks=pytest.mark.slow)])
def test_loading_ladder_follows_the_branch_of_a_fine_path(twist_deg, end_distance):
    # the ladder's steps (LADDER_STEP in sqrt(1 - D/L)) are coarse enough to be cheap and fine
    # enough to keep the branch a path of 48 steps follows, snaps included (at 355 deg and 50
    # elements the rod snaps near 16.6 cm: the slow case), up to the symmetry
    tw, d = math.radians(twist_deg), end_distance
    fine = statics.loading_path(MAT, tw, end_distances=48, d_min=d, n_elements=50).equilibria[-1]
    laddered = statics.loaded_equilibrium(MAT, d, tw, n_elements=50)
    assert laddered.kappa_max == pytest.approx(fine.kappa_max, rel=1e-6)
    assert _distance_up_to_symmetry(laddered.positions, fine.positions, d) < 1e-6 * L
