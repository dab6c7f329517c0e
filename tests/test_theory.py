"""theory.py against closed forms and the numbers the paper states."""

import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.model import theory
from rodbreak.model.fracture import stress_profile
from rodbreak.errors import ParameterError


@pytest.fixture
def material():
    return rb.spaghetti()


# --- critical curves (Eqs. 3-5) and yield ------------------------------------------------


def closed_form_kappa(twist, m, sigma_c, criterion):
    """kappa_c(Tw) solved by hand from the printed Eqs. 3, 4, 5."""
    E, mu, r, L = m.youngs_modulus, m.shear_modulus, m.radius, m.length
    b = mu * twist / L
    if criterion == "paper":
        return 2.0 / (E * r) * np.sqrt(sigma_c ** 2 - 0.5 * (mu * r * twist / L) ** 2)
    if criterion == "von_mises":
        return 2.0 / (E * r) * np.sqrt(sigma_c ** 2 - 0.75 * (mu * r * twist / L) ** 2)
    # Eq. 5: S - b^2 - a^2 = a sqrt(a^2 + 2 b^2) with S = sigma_c^2 / r^2, a = E kappa  ->  a^2 = (S - b^2)^2 / (2 S)
    S = sigma_c ** 2 / r ** 2
    return (S - b ** 2) / np.sqrt(2.0 * S) / E


@pytest.mark.parametrize("criterion,sigma_c", [("paper", 1.9e7), ("von_mises", 1.9e7), ("principal", 5.3e7)])
def test_critical_curve_matches_closed_form_and_reaches_sigma_c(material, criterion, sigma_c):
    tw_yield = theory.yield_twist(material, sigma_c, criterion)
    twist = np.linspace(-0.99, 0.99, 41) * tw_yield
    kappa = theory.critical_curve(twist, material, sigma_c, criterion)
    np.testing.assert_allclose(kappa, closed_form_kappa(twist, material, sigma_c, criterion), rtol=1e-12)
    stress = stress_profile(kappa, twist / material.length, material, criterion)
    np.testing.assert_allclose(stress, sigma_c, rtol=1e-12)


def test_critical_curve_nan_beyond_yield_and_keeps_shape(material):
    tw_yield = theory.yield_twist(material)
    twist = np.array([[0.0, 0.5 * tw_yield], [1.001 * tw_yield, -2.0 * tw_yield]])
    kappa = theory.critical_curve(twist, material)
    assert kappa.shape == (2, 2)
    assert np.isfinite(kappa[0]).all() and np.isnan(kappa[1]).all()
    # zero twist: kappa_c = 2 sigma_c / (E r) = 14.3 1/m for spaghetti (paper: of the order of 10 1/m)
    assert kappa[0, 0] == pytest.approx(2 * 1.9e7 / (3.8e9 * 0.7e-3), rel=1e-12)
    assert theory.critical_curve(tw_yield, material) == pytest.approx(0.0, abs=1e-6)


def test_yield_twist_is_about_360_degrees(material):
    tw = theory.yield_twist(material)
    assert tw == pytest.approx(math.sqrt(2) * 1.9e7 * 0.24 / (material.shear_modulus * 0.7e-3), rel=1e-12)
    assert 355.0 < math.degrees(tw) < 365.0  # paper: torsional failure at ~360 degrees
    # von Mises: factor 2/sqrt(3) instead of sqrt(2)
    assert theory.yield_twist(material, criterion="von_mises") == pytest.approx(tw * math.sqrt(2.0 / 3.0), rel=1e-12)


def test_critical_curve_rejects_non_finite_twist(material):
    with pytest.raises(ParameterError, match="twist"):
        theory.critical_curve([0.0, np.nan], material)


# --- binary fracture (Eq. 7) ----------------------------------------------------------------


def test_binary_limit_closed_form_and_predicate(material):
    twist = np.array([0.0, 1.0, 4.0, -4.0])
    limit = theory.binary_curvature_limit(twist, material, C=1.5)
    expected = np.abs(twist) / (math.sqrt(2) * 0.24 * 1.3 * math.sqrt(1.25))
    np.testing.assert_allclose(limit, expected, rtol=1e-12)
    assert list(theory.is_binary(limit * 0.99, twist, material)) == [False, True, True, True]
    assert not theory.is_binary(limit[2] * 1.01, twist[2], material)
    # a larger C lowers the line
    assert theory.binary_curvature_limit(4.0, material, C=2.0) < limit[2]
    with pytest.raises(ParameterError, match="C must be > 1"):
        theory.binary_curvature_limit(1.0, material, C=1.0)


def test_binary_line_is_eq3_with_curvature_times_C(material):
    """On the line, C kappa_c at zero twist stress equals sigma_c exactly (the derivation of Eq. 7)."""
    for C in (1.2, 1.5, 3.0):
        tw = theory.binary_onset_twist(material, C=C)
        kappa = theory.critical_curve(tw, material)
        assert kappa == pytest.approx(theory.binary_curvature_limit(tw, material, C), rel=1e-9)
        assert stress_profile(C * kappa, 0.0, material) == pytest.approx(1.9e7, rel=1e-9)


def test_binary_onset_twist_closed_form_and_paper_value(material):
    C = 1.5
    tw = theory.binary_onset_twist(material, C=C)
    assert tw == pytest.approx(theory.yield_twist(material) * math.sqrt(C ** 2 - 1) / C, rel=1e-10)
    # Eq. 7 line = Eq. 3 ellipse solved by hand from the paper's constants: Tw* = Tw_y sqrt(C^2 - 1) / C
    tw_yield_by_hand = math.sqrt(2) * 1.9e7 * 0.24 / (3.8e9 / 2.6 * 0.7e-3)
    assert tw == pytest.approx(tw_yield_by_hand * math.sqrt(1.25) / 1.5, rel=1e-10)
    # paper: binary fracture dominates above ~250 degrees; the ideal-rod line gives 269 degrees
    assert 250.0 < math.degrees(tw) < 280.0
    # Eq. 7 line is independent of sigma_c but the onset scales with it
    assert theory.binary_onset_twist(material, sigma_c=2 * 1.9e7) == pytest.approx(2 * tw, rel=1e-9)


# --- time scales (Eq. 6) --------------------------------------------------------------------


def test_front_time_ratio_consistent_and_paper_claim(material):
    lam = 0.03
    ratio = theory.front_time_ratio(material, lam)
    assert ratio == pytest.approx(theory.bending_packet_time(material, lam) / theory.twist_front_time(material, lam),
                                  rel=1e-12)
    assert ratio == pytest.approx(0.03 / (2 * math.pi * 0.7e-3) / math.sqrt(2.6), rel=1e-12)
    # from the paper's definitions: T_b^0 = (lambda^2 / 2 pi r) sqrt(rho / E), T_theta^0 = lambda / sqrt(mu / rho)
    t_b = 0.03 ** 2 / (2 * math.pi * 0.7e-3) * math.sqrt(1500 / 3.8e9)
    t_theta = 0.03 / math.sqrt(3.8e9 / 2.6 / 1500)
    assert theory.bending_packet_time(material, lam) == pytest.approx(t_b, rel=1e-12)
    assert theory.twist_front_time(material, lam) == pytest.approx(t_theta, rel=1e-12)
    assert ratio > 4.0  # paper: T_b^0 > 4 T_theta^0


def test_diffusion_ratio_bound_consistent_and_paper_claim(material):
    lam = 0.03
    critical = material.with_(twist_damping=material.critical_twist_damping)
    ells = np.linspace(0.01, material.length / 2, 12)
    for ell in ells:
        bound = theory.diffusion_time_ratio_bound(material, lam, ell)
        direct = theory.bending_packet_time(material, lam, ell) / theory.twist_diffusion_time(critical, ell)
        assert bound == pytest.approx(direct, rel=1e-12)
        assert bound > 2.0  # paper: T_b^l > 2 T_theta^l for all l < L/2
        with_b = theory.diffusion_time_ratio_bound(material, lam, ell, material.twist_damping)
        assert with_b == pytest.approx(theory.bending_packet_time(material, lam, ell)
                                       / theory.twist_diffusion_time(material, ell), rel=1e-12)
        # by hand: T_k0^l = (lambda l / 2 pi r) sqrt(rho / E), T_theta^l = pi l^2 / (c_theta L), c_theta = sqrt(mu / rho)
        by_hand = (lam * ell / (2 * math.pi * 0.7e-3) * math.sqrt(1500 / 3.8e9)
                   / (math.pi * ell ** 2 / (math.sqrt(3.8e9 / 2.6 / 1500) * 0.24)))
        assert bound == pytest.approx(by_hand, rel=1e-12)


def test_dissipation_time_is_about_twice_bending_time(material):
    ratio = theory.dissipation_time_ratio(material, 0.03)
    expected = (0.24 / material.twist_wave_speed) / (0.03 ** 2 / (2 * math.pi * 0.7e-3) * math.sqrt(1500 / 3.8e9))
    assert ratio == pytest.approx(expected, rel=1e-12)
    assert abs(ratio - 2.0) < 0.15  # paper: T_theta^diss ~ 2 T_b^0 (1.89)


def test_time_scales_dict(material):
    """Each entry against the paper's closed forms from the spaghetti constants (lambda_0 = 3 cm, b = 1.68e4 1/s)."""
    scales = theory.time_scales(material)
    assert scales["min_fragment_length_m"] == material.min_fragment_length == 0.03
    c_theta, root = math.sqrt(3.8e9 / 2.6 / 1500), math.sqrt(1500 / 3.8e9)
    by_hand = {"twist_front_time_s": 0.03 / c_theta,
               "bending_packet_time_s": 0.03 ** 2 / (2 * math.pi * 0.7e-3) * root,
               "twist_dissipation_time_s": 0.24 / c_theta,
               "twist_diffusion_time_half_length_s": 1.68e4 * 0.12 ** 2 / c_theta ** 2,
               "bending_packet_time_half_length_s": 0.03 * 0.12 / (2 * math.pi * 0.7e-3) * root}
    for name, value in by_hand.items():
        assert scales[name] == pytest.approx(value, rel=1e-12), name
    assert scales["front_time_ratio"] == pytest.approx(
        scales["bending_packet_time_s"] / scales["twist_front_time_s"], rel=1e-12)
    assert scales["diffusion_time_ratio_bound_half_length_material_b"] == pytest.approx(
        scales["bending_packet_time_half_length_s"] / scales["twist_diffusion_time_half_length_s"], rel=1e-12)


# --- quench ---------------------------------------------------------------------------------


def test_quench_scalings():
    v = np.array([3e-3, 48e-3, 3e-3 / 16])
    lam = theory.quench_fragment_length(v)
    np.testing.assert_allclose(lam, [0.03, 0.015, 0.06], rtol=1e-12)
    n = theory.quench_fragment_number(v)
    np.testing.assert_allclose(n, [8.0, 16.0, 4.0], rtol=1e-12)  # N_0 = L / lambda_0 = 8
    np.testing.assert_allclose(n * lam, 0.24, rtol=1e-12)
    np.testing.assert_allclose(theory.quench_fragment_number(v, reference_number=3.0), [3.0, 6.0, 1.5], rtol=1e-12)
    np.testing.assert_allclose(theory.quench_fragment_length(1.0, 0.036, 1.0), 0.036)
    with pytest.raises(ParameterError, match="speed"):
        theory.quench_fragment_length([1e-3, 0.0])


def test_energy_densities_paper_numbers(material):
    e_p = theory.bending_energy_density(material, 10.0)
    e_k = theory.kinetic_energy_density(material, 1.0)
    assert e_p == pytest.approx(3.8e9 * math.pi * 0.7e-3 ** 4 / 4 * 100, rel=1e-12)
    assert e_k == pytest.approx(1500 * math.pi * 0.7e-3 ** 2 / 2, rel=1e-12)
    assert 0.05 < e_p < 0.2  # paper: E_P ~ 1e-1 J/m
    assert 5e-4 < e_k < 2e-3  # paper: E_K ~ 1e-3 J/m at 1 m/s
    ratio = theory.kinetic_to_bending_ratio(material, np.array([1.0, 2.0]), np.array([10.0, 20.0]))
    np.testing.assert_allclose(ratio, e_k / e_p, rtol=1e-12)  # E_K / E_P ~ v^2 / kappa^2
    assert ratio[0] < 0.05
