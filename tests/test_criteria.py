"""Tests of the stress criteria and critical curves (rodbreak.fracture, section 1)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rodbreak.fracture import (CRITERIA, critical_curvature, criterion_code, stress_by_code,
                               stress_paper, stress_principal, stress_profile, stress_von_mises,
                               yield_twist_density)
from rodbreak.material import Material, ParameterError, spaghetti

SPAG = spaghetti()
SIGMA_C = 1.9e7
KERNELS = {"paper": stress_paper, "von_mises": stress_von_mises, "principal": stress_principal}
# E = 4, mu = 2 (nu = 0), r = 1: numbers small enough to do by hand
UNIT = Material(length=10.0, radius=1.0, density=1.0, youngs_modulus=4.0, poisson_ratio=0.0)


def test_codes():
    assert CRITERIA == {"paper": 0, "von_mises": 1, "principal": 2}
    for name, code in CRITERIA.items():
        assert criterion_code(name) == code and criterion_code(code) == code


@pytest.mark.parametrize("kappa, tw, expected_sq", [
    # E = 4, mu = 2, r = 1: (E kappa)^2 = 16 kappa^2, (mu tw)^2 = 4 tw^2
    (1.0, 1.0, {"paper": 16 / 4 + 4 / 2, "von_mises": 16 / 4 + 3, "principal": 4 + 16 + 4 * math.sqrt(24)}),
    (1.0, 0.0, {"paper": 4.0, "von_mises": 4.0, "principal": 32.0}),
    (0.0, 1.0, {"paper": 2.0, "von_mises": 3.0, "principal": 4.0}),
    (-2.0, 3.0, {"paper": 64 / 4 + 36 / 2, "von_mises": 16 + 27, "principal": 36 + 64 + 8 * math.sqrt(64 + 72)}),
])
def test_hand_values(kappa, tw, expected_sq):
    for name, kernel in KERNELS.items():
        assert kernel(kappa, tw, 4.0, 2.0, 1.0) ** 2 == pytest.approx(expected_sq[name], rel=1e-14)
        assert stress_by_code(CRITERIA[name], kappa, tw, 4.0, 2.0, 1.0) ** 2 == pytest.approx(
            expected_sq[name], rel=1e-14)
        got = stress_profile(np.array([kappa]), np.array([tw]), UNIT, name)
        assert got[0] ** 2 == pytest.approx(expected_sq[name], rel=1e-14)


def test_spaghetti_bending_only():
    """At zero twist: sigma = E r kappa / 2 (Eqs. 2, 4) and sqrt(2) E r kappa (Eq. 5): sigma_c^P / sigma_c = 2 sqrt(2)."""
    E, mu, r, kappa = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius, 10.0
    assert stress_paper(kappa, 0.0, E, mu, r) == pytest.approx(3.8e9 * 0.7e-3 * 10 / 2, rel=1e-14)
    assert stress_von_mises(kappa, 0.0, E, mu, r) == pytest.approx(3.8e9 * 0.7e-3 * 10 / 2, rel=1e-14)
    assert stress_principal(kappa, 0.0, E, mu, r) == pytest.approx(math.sqrt(2) * 3.8e9 * 0.7e-3 * 10, rel=1e-14)
    # the paper's fitted values sigma_c^P = 5.3e7 and sigma_c = 1.9e7 agree with that ratio to 2 %
    assert 5.3e7 / 1.9e7 == pytest.approx(2 * math.sqrt(2), rel=0.02)


@given(kappa=st.floats(0, 200), tw=st.floats(-200, 200))
@settings(max_examples=60, deadline=None)
def test_principal_is_largest_eigenvalue(kappa, tw):
    """Eq. 5 as printed = largest principal stress of [[s_b, t], [t, 0]] with s_b = sqrt(2) E r kappa, t = mu r tw."""
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    sb, t = math.sqrt(2) * E * r * kappa, mu * r * tw
    top = np.linalg.eigvalsh(np.array([[sb, t], [t, 0.0]]))[-1]
    assert stress_principal(kappa, tw, E, mu, r) == pytest.approx(top, rel=1e-12, abs=1e-6)


def test_twist_terms_match_cross_section_average():
    """At zero curvature, (1 / 2 pi r^2) int tr(S^T S) dA with shear mu tw rho gives Eq. 2; von Mises (x3/2) gives Eq. 4."""
    mu, r, tw = SPAG.shear_modulus, SPAG.radius, 17.0
    rho = np.linspace(0, r, 200001)
    integrand = 2 * (mu * tw * rho) ** 2 * 2 * np.pi * rho  # two shear entries of S, ring area
    mean = np.trapezoid(integrand, rho) / (2 * np.pi * r ** 2)
    assert stress_paper(0.0, tw, SPAG.youngs_modulus, mu, r) ** 2 == pytest.approx(mean, rel=1e-9)
    assert stress_von_mises(0.0, tw, SPAG.youngs_modulus, mu, r) ** 2 == pytest.approx(1.5 * mean, rel=1e-9)


@pytest.mark.parametrize("name", list(CRITERIA))
def test_monotone(name):
    kappa = np.linspace(0, 50, 501)
    tw = np.linspace(0, 40, 401)
    along_kappa = stress_profile(kappa, 12.0, SPAG, name)
    along_twist = stress_profile(3.0, tw, SPAG, name)
    assert np.all(np.diff(along_kappa) > 0) and np.all(np.diff(along_twist) > 0)
    # even in the twist density and in the sign of the curvature
    np.testing.assert_array_equal(stress_profile(3.0, -tw, SPAG, name), along_twist)
    np.testing.assert_array_equal(stress_profile(-kappa, 12.0, SPAG, name), along_kappa)


@pytest.mark.parametrize("name", list(CRITERIA))
def test_kernel_matches_profile(name):
    rng = np.random.default_rng(7)
    kappa = rng.uniform(-60, 60, (4, 50))
    tw = rng.uniform(-30, 30, (4, 50))
    profile = stress_profile(kappa, tw, SPAG, name)
    assert profile.shape == (4, 50)
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    code = criterion_code(name)
    by_code = np.array([[stress_by_code(code, k, t, E, mu, r) for k, t in zip(kr, tr)] for kr, tr in zip(kappa, tw)])
    direct = np.array([[KERNELS[name](k, t, E, mu, r) for k, t in zip(kr, tr)] for kr, tr in zip(kappa, tw)])
    np.testing.assert_allclose(by_code, profile, rtol=1e-14)
    np.testing.assert_array_equal(by_code, direct)


def test_profile_broadcasts_uniform_twist():
    kappa = np.linspace(0, 20, 11)
    out = stress_profile(kappa, 5.0, SPAG)
    assert out.shape == (11,)
    np.testing.assert_allclose(out, stress_profile(kappa, np.full(11, 5.0), SPAG), rtol=0)


def test_critical_ellipse_eq3():
    """Paper Eq. 3: sigma_c^2 = E^2 r^2 kappa_c^2 / 4 + mu^2 r^2 (Tw / L)^2 / 2, checked by hand at Tw = 180 deg."""
    E, mu, r, L = 3.8e9, 3.8e9 / 2.6, 0.7e-3, 0.24
    tw = math.pi / L
    expected = 2 * math.sqrt(SIGMA_C ** 2 - 0.5 * (mu * r * tw) ** 2) / (E * r)
    assert critical_curvature(SIGMA_C, tw, SPAG) == pytest.approx(expected, rel=1e-13)
    assert critical_curvature(SIGMA_C, 0.0, SPAG) == pytest.approx(2 * SIGMA_C / (E * r), rel=1e-14)
    assert critical_curvature(SIGMA_C, 0.0, SPAG, "principal") == pytest.approx(SIGMA_C / (math.sqrt(2) * E * r),
                                                                                 rel=1e-14)
    # sigma_c defaults to the material's critical_stress
    assert critical_curvature(None, tw, SPAG) == critical_curvature(SIGMA_C, tw, SPAG)


@pytest.mark.parametrize("name", list(CRITERIA))
@given(kappa=st.one_of(st.just(0.0), st.floats(1e-30, 300)),
       tw=st.one_of(st.just(0.0), st.floats(-300, -1e-30), st.floats(1e-30, 300)))
@settings(max_examples=80, deadline=None)
def test_critical_curvature_round_trip(name, kappa, tw):
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    sigma = KERNELS[name](kappa, tw, E, mu, r)
    if sigma == 0.0:
        return
    kc = critical_curvature(sigma, tw, SPAG, name)
    # the inverse is ill-conditioned (like sqrt) only where the twist alone nearly reaches sigma
    assert kc == pytest.approx(kappa, rel=1e-10, abs=3e-7 * sigma / (E * r))
    assert KERNELS[name](kc, tw, E, mu, r) == pytest.approx(sigma, rel=1e-12)


@pytest.mark.parametrize("name", list(CRITERIA))
def test_critical_curvature_decreases_to_zero_at_yield(name):
    tw_y = yield_twist_density(SIGMA_C, SPAG, name)
    tws = np.linspace(0, tw_y, 50)
    kcs = np.array([critical_curvature(SIGMA_C, t, SPAG, name) for t in tws])
    assert np.all(np.diff(kcs) < 0) and kcs[-1] == pytest.approx(0.0, abs=1e-12)
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    assert KERNELS[name](0.0, tw_y, E, mu, r) == pytest.approx(SIGMA_C, rel=1e-14)
    with pytest.raises(ParameterError, match="twist alone exceeds sigma_c"):
        critical_curvature(SIGMA_C, 1.001 * tw_y, SPAG, name)
    with pytest.raises(ParameterError, match="twist alone exceeds sigma_c"):
        critical_curvature(SIGMA_C, -1.001 * tw_y, SPAG, name)


def test_spaghetti_yield_twist_is_about_one_turn():
    """sqrt(2) sigma_c L / (mu r) = sqrt(2) 1.9e7 0.24 / (1.4615e9 0.7e-3) = 6.303 rad = 361.2 deg."""
    total = yield_twist_density(SIGMA_C, SPAG) * SPAG.length
    assert math.degrees(total) == pytest.approx(361.16, abs=0.01)
    assert abs(math.degrees(total) - 360) < 5
    vm = yield_twist_density(SIGMA_C, SPAG, "von_mises") * SPAG.length
    pr = yield_twist_density(SIGMA_C, SPAG, "principal") * SPAG.length
    assert vm / total == pytest.approx(math.sqrt(2 / 3), rel=1e-14)
    assert pr / total == pytest.approx(1 / math.sqrt(2), rel=1e-14)


def test_bad_input_raises():
    for bad in ("Paper", "tresca", "", 3, -1, True, None, 1.0):
        with pytest.raises(ParameterError, match=r"criterion must be one of \['paper', 'von_mises', 'principal'\]"):
            criterion_code(bad)
    with pytest.raises(ParameterError, match="criterion"):
        stress_profile(np.ones(3), 0.0, SPAG, "tresca")
    with pytest.raises(ParameterError, match="criterion code"):
        stress_by_code(3, 1.0, 1.0, 4.0, 2.0, 1.0)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match="sigma_c"):
            critical_curvature(bad, 0.0, SPAG)
        with pytest.raises(ParameterError, match="sigma_c"):
            yield_twist_density(bad, SPAG)
    with pytest.raises(ParameterError, match="twist_density"):
        critical_curvature(SIGMA_C, float("nan"), SPAG)
    with pytest.raises(ParameterError, match="no critical_stress"):
        critical_curvature(None, 0.0, SPAG.with_(critical_stress=None))
    with pytest.raises(ParameterError, match="criterion"):
        critical_curvature(SIGMA_C, 0.0, SPAG, "vonmises")
