"""Tests of the stress criteria and critical curves (rodbreak.model.fracture, section 1)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rodbreak.model.fracture import (CRITERIA, critical_curvature, criterion_code, criterion_name,
                                     stress_by_code, stress_paper, stress_principal, stress_profile,
                                     stress_von_mises, yield_twist_density)
from rodbreak.errors import ParameterError
from rodbreak.model.material import Material, spaghetti

SPAG = spaghetti()
SIGMA_C = 1.9e7
KERNELS = {"paper": stress_paper, "von_mises": stress_von_mises, "principal": stress_principal}
# E = 4, mu = 2 (nu = 0), r = 1: numbers small enough to do by hand
UNIT = Material(length=10.0, radius=1.0, density=1.0, youngs_modulus=4.0, poisson_ratio=0.0)


def test_codes_round_trip_and_select_their_kernel():
    """name -> code -> name for every criterion; the codes are distinct and the compiled dispatch on a
    code evaluates the kernel of that name (the documented names: Eq. 2, Eq. 4, Eq. 5)."""
    assert sorted(CRITERIA) == ["paper", "principal", "von_mises"]
    codes = [criterion_code(name) for name in CRITERIA]
    assert len(set(codes)) == len(codes)
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    for name in CRITERIA:
        code = criterion_code(name)
        assert isinstance(code, int) and not isinstance(code, bool)
        assert criterion_name(code) == name and criterion_name(name) == name
        assert criterion_code(code) == code and criterion_code(np.int64(code)) == code
        for kappa, tw in ((7.0, 0.0), (0.0, 11.0), (13.0, -17.0)):
            assert stress_by_code(code, kappa, tw, E, mu, r) == KERNELS[name](kappa, tw, E, mu, r)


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


def test_paper_fitted_sigma_c_pair_gives_one_zero_twist_curvature():
    """The paper fits sigma_c = 1.9e7 Pa (Eq. 3) and sigma_c^P = 5.3e7 Pa (Eq. 5) to the same data at zero
    twist: both criteria must then put kappa_c at nearly the same curvature (2 sigma_c / E r against
    sigma_c^P / (sqrt(2) E r): 14.29 and 14.09 1/m, within the 2 sqrt(2) / 2.79 = 1.4 % of the fits)."""
    paper = critical_curvature(1.9e7, 0.0, SPAG, "paper")
    principal = critical_curvature(5.3e7, 0.0, SPAG, "principal")
    assert paper == pytest.approx(2 * 1.9e7 / (3.8e9 * 0.7e-3), rel=1e-14)
    assert principal == pytest.approx(paper, rel=0.015)
    # and the zero-twist stresses of one curvature stand in the ratio of the two fitted values
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    assert stress_principal(paper, 0.0, E, mu, r) / stress_paper(paper, 0.0, E, mu, r) == pytest.approx(
        5.3e7 / 1.9e7, rel=0.015)


def surface_stress_tensor(normal, shear):
    """3x3 Cauchy stress at a surface point of the section: axial normal stress, torsional shear in the section plane."""
    return np.array([[0.0, 0.0, 0.0], [0.0, 0.0, shear], [0.0, shear, normal]])


@given(kappa=st.floats(-200, 200), tw=st.floats(-200, 200))
@settings(max_examples=60, deadline=None)
def test_principal_is_largest_eigenvalue_on_the_surface(kappa, tw):
    """Eq. 5 as printed = max over the surface circle of the largest eigenvalue of the 3x3 stress tensor with
    axial stress s_b sin(phi), s_b = sqrt(2) E r |kappa|, and torsional shear mu r tw (a numerical eigen-solve)."""
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    sb, t = math.sqrt(2) * E * r * abs(kappa), mu * r * tw
    phis = np.linspace(-math.pi, math.pi, 721)  # phi = +-pi / 2 (the outer fibres) are on the grid
    tops = [np.linalg.eigvalsh(surface_stress_tensor(sb * math.sin(phi), t))[-1] for phi in phis]
    scale = max(sb, abs(t), 1.0)
    assert stress_principal(kappa, tw, E, mu, r) == pytest.approx(max(tops), rel=1e-12, abs=1e-12 * scale)
    assert stress_by_code(criterion_code("principal"), kappa, tw, E, mu, r) == pytest.approx(
        max(tops), rel=1e-12, abs=1e-12 * scale)


def section_average(kappa, tw, invariant):
    """(1 / 2 pi r^2) int invariant(S) dA over the spaghetti section, S the 3x3 stress tensor of bending
    (E kappa y) plus torsion (shear mu tw rho, azimuthal); Gauss-Legendre in rho and the trapezoid rule in
    phi are exact for these quadratic invariants."""
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    nodes, weights = np.polynomial.legendre.leggauss(4)
    rho, w_rho = 0.5 * r * (nodes + 1), 0.5 * r * weights
    phi = np.arange(16) * 2 * np.pi / 16
    R, P = np.meshgrid(rho, phi, indexing="ij")
    x, y = R * np.cos(P), R * np.sin(P)
    S = np.zeros(R.shape + (3, 3))
    S[..., 2, 2] = E * kappa * y
    S[..., 0, 2] = S[..., 2, 0] = -mu * tw * y
    S[..., 1, 2] = S[..., 2, 1] = mu * tw * x
    integral = np.sum(invariant(S) * R * w_rho[:, None]) * 2 * np.pi / 16
    return integral / (2 * np.pi * r ** 2)


def von_mises_squared(S):
    """sigma_VM^2 = 3/2 s:s with s the deviator of S (the tensor definition)."""
    dev = S - np.trace(S, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3
    return 1.5 * np.einsum("...ij,...ij->...", dev, dev)


def frobenius_squared(S):
    """tr(S^T S), the invariant of Eq. 2."""
    return np.einsum("...ij,...ij->...", S, S)


@pytest.mark.parametrize("kappa, tw", [(0.0, 17.0), (9.0, 0.0), (9.0, -17.0)])
def test_eqs_2_and_4_against_the_stress_tensor(kappa, tw):
    """Section averages (1 / 2 pi r^2) int tr(S^T S) dA (Eq. 2) and int sigma_VM^2 dA (Eq. 4, von Mises from the
    deviator) from the full tensor: the twist terms agree, the printed bending term E^2 r^2 kappa^2 / 4 is twice
    the average E^2 r^2 kappa^2 / 8 (fracture.py keeps the printed factors)."""
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    extra = (E * r * kappa) ** 2 / 8
    assert stress_paper(kappa, tw, E, mu, r) ** 2 == pytest.approx(
        section_average(kappa, tw, frobenius_squared) + extra, rel=1e-12)
    assert stress_von_mises(kappa, tw, E, mu, r) ** 2 == pytest.approx(
        section_average(kappa, tw, von_mises_squared) + extra, rel=1e-12)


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


@pytest.mark.parametrize("name, twist_factor", [("paper", math.sqrt(0.5)), ("von_mises", math.sqrt(0.75))])
def test_points_on_the_critical_ellipses_reach_sigma_c(name, twist_factor):
    """Eq. 3 / Eq. 4 ellipses: E r kappa / 2 = sigma_c sin(phi), f mu r tw = sigma_c cos(phi) (f^2 = 1/2 or 3/4)
    give sigma = sigma_c, and kappa_c(tw) returns the point's kappa; phi = 0 is the pure-torsion yield."""
    E, mu, r = SPAG.youngs_modulus, SPAG.shear_modulus, SPAG.radius
    for phi in np.linspace(0.0, math.pi / 2, 19):
        kappa = 2 * SIGMA_C * math.sin(phi) / (E * r)
        tw = SIGMA_C * math.cos(phi) / (twist_factor * mu * r)
        assert KERNELS[name](kappa, tw, E, mu, r) == pytest.approx(SIGMA_C, rel=1e-14)
        assert KERNELS[name](kappa, -tw, E, mu, r) == pytest.approx(SIGMA_C, rel=1e-14)
        # the inverse is sqrt-conditioned at yield: kappa_c(0) sqrt(2 eps) there
        floor = 2 * SIGMA_C / (E * r) * math.sqrt(2 * np.finfo(float).eps)
        assert critical_curvature(SIGMA_C, tw, SPAG, name) == pytest.approx(kappa, rel=1e-12, abs=floor)
    assert yield_twist_density(SIGMA_C, SPAG, name) == pytest.approx(SIGMA_C / (twist_factor * mu * r), rel=1e-14)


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
    """sqrt(2) sigma_c L / (mu r) with the paper's constants (mu = E / 2.6) = 6.303 rad = 361.2 deg: about one turn."""
    total = yield_twist_density(SIGMA_C, SPAG) * SPAG.length
    assert total == pytest.approx(math.sqrt(2) * 1.9e7 * 0.24 / (3.8e9 / 2.6 * 0.7e-3), rel=1e-14)
    assert abs(math.degrees(total) - 360) < 5  # paper: torsional failure at about 360 degrees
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
