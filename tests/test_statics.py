"""Quasi-static equilibria (statics.py): elastica limit, twist, errors, and rest under dynamics."""

import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak import fracture, statics
from rodbreak.dynamics import elastic_state
from rodbreak.elastica import solve_end_distance, solve_max_curvature
from rodbreak.material import ParameterError
from rodbreak.statics import StaticsError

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
    eq = statics.equilibrium(MAT, ratio * L, 0.0, n_elements=50)
    el = solve_end_distance(ratio * L, L)
    k, kk = math.sqrt(el.m), el.quarter_period
    assert eq.kappa_max * L == pytest.approx(4 * k * kk, rel=3e-3)
    assert eq.end_force == pytest.approx(4 * kk ** 2 * EI / L ** 2, rel=5e-3)
    assert eq.energy == pytest.approx(el.energy(EI), rel=5e-3)
    assert eq.peak_index == 25 and eq.out_of_plane == 0.0 and eq.stable
    # stress is pure bending, Eq. 2 with zero twist
    assert eq.peak_stress == pytest.approx(E * R * eq.kappa_max / 2, rel=1e-12)
    assert eq.residual <= 1e-7 and eq.converged


def test_shape_follows_the_elastica():
    eq = statics.equilibrium(MAT, 0.7 * L)
    x, y, _, kappa = solve_end_distance(0.7 * L, L).shape(eq.arc_length)
    assert np.max(np.abs(eq.positions[:, 0] - x)) < 1e-3 * L
    assert np.max(np.abs(eq.positions[:, 1] - y)) < 1e-3 * L
    assert np.max(np.abs(eq.curvature[1:-1] - kappa[1:-1])) < 5e-3 * np.max(kappa)


def test_convergence_with_elements_is_monotone():
    el = solve_end_distance(0.75 * L, L)
    errors = [abs(statics.equilibrium(MAT, 0.75 * L, n_elements=n).kappa_max / el.kappa_max - 1)
              for n in (25, 50, 100, 200)]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    assert errors[0] > 4 * errors[1]  # second order while the discretisation error dominates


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
    peaks = [eq.peak_stress for eq in twisted_series]
    assert all(a < b for a, b in zip(peaks, peaks[1:]))
    for deg, eq in zip(TWISTS_DEG, twisted_series):
        density = math.radians(deg) / L
        predicted = R * math.sqrt(E ** 2 * eq.kappa_max ** 2 / 4 + MU ** 2 * density ** 2 / 2)
        assert eq.peak_stress == pytest.approx(predicted, rel=1e-2), deg
        assert eq.stable and eq.residual < 1e-7


def test_twist_density_is_uniform_and_about_tw_over_l(twisted_series):
    # an isotropic rod in equilibrium carries a constant twisting moment GJ theta'
    for deg, eq in zip(TWISTS_DEG[1:], twisted_series[1:]):
        density = math.radians(deg) / L
        td = eq.twist_density
        assert np.ptp(td) < 1e-6 * density
        # slightly below Tw / L: the non-planar centre line takes part of the imposed rotation
        assert 0.97 * density < td.mean() < density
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
    original = statics._escape_step
    monkeypatch.setattr(statics, "_escape_step", lambda *a: escapes.append(1) or original(*a))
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
    el = solve_max_curvature(2 * sigma / (E * R), L)
    assert path.fracture_end_distance == pytest.approx(el.end_distance, rel=2e-3)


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
    # Eq. 3 with the uniform twist density Tw / L predicts nearly the same critical curvature
    assert kappa == pytest.approx(fracture.critical_curvature(None, tw / L, MAT), rel=2e-2)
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
    from rodbreak.statics import equilibrium, loaded_equilibrium, loading_path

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
