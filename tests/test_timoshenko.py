"""The Timoshenko closed forms of theory.py against exact limits, an independent discrete beam and the
issue's numbers for spaghetti."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.linalg import eigh

import rodbreak as rb
from rodbreak.errors import ParameterError
from rodbreak.model import theory


@pytest.fixture
def material():
    return rb.spaghetti()


def _alpha_g_a(material) -> float:
    """alpha G A [N] of the circular section."""
    return theory.timoshenko_shear_coefficient(material.poisson_ratio) * material.shear_modulus * material.area


def test_shear_coefficient_of_a_circle():
    assert theory.timoshenko_shear_coefficient(0.3) == pytest.approx(39.0 / 44.0, rel=1e-15)  # 0.886
    assert theory.timoshenko_shear_coefficient(0.0) == pytest.approx(6.0 / 7.0, rel=1e-15)
    assert theory.timoshenko_shear_coefficient(0.5) == pytest.approx(0.9, rel=1e-15)
    with pytest.raises(ParameterError, match="poisson_ratio"):
        theory.timoshenko_shear_coefficient(0.6)


@pytest.mark.parametrize("kr", [1e-3, 1e-2])
def test_euler_bernoulli_limit_at_small_kr(material, kr):
    """1 - omega_T / omega_EB -> (k r)^2 (1 + E / (alpha G)) / 8, twice that for the group velocity."""
    k = kr / material.radius
    coefficient = (1.0 + material.youngs_modulus / (_alpha_g_a(material) / material.area)) / 8.0
    frequency_gap = 1.0 - theory.timoshenko_frequency(k, material) / theory.euler_bernoulli_frequency(k, material)
    speed_gap = 1.0 - (theory.timoshenko_group_velocity(k, material)
                       / theory.euler_bernoulli_group_velocity(k, material))
    # next order is O((k r)^4): relative error of the coefficient ~ (k r)^2
    assert frequency_gap / kr ** 2 == pytest.approx(coefficient, rel=5 * kr ** 2)
    assert speed_gap / kr ** 2 == pytest.approx(2.0 * coefficient, rel=10 * kr ** 2)


def test_euler_bernoulli_forms(material):
    k = np.array([0.0, 100.0, 1000.0])
    c_b = math.sqrt(material.bending_stiffness / material.mass_per_length)
    np.testing.assert_allclose(theory.euler_bernoulli_frequency(k, material), k ** 2 * c_b, rtol=1e-14)
    np.testing.assert_allclose(theory.euler_bernoulli_group_velocity(k, material), 2 * k * c_b, rtol=1e-14)


def test_shear_branch_cut_off(material):
    cutoff = math.sqrt(_alpha_g_a(material) / (material.density * material.second_moment))
    assert theory.timoshenko_cutoff_frequency(material) == pytest.approx(cutoff, rel=1e-14)
    assert theory.timoshenko_frequency(0.0, material, branch=2) == pytest.approx(cutoff, rel=1e-14)
    assert theory.timoshenko_frequency(1.0, material, branch=2) == pytest.approx(cutoff, rel=1e-6)
    assert theory.timoshenko_frequency(1.0, material, branch=2) > cutoff
    assert theory.timoshenko_frequency(0.0, material, branch=1) == 0.0
    assert theory.timoshenko_group_velocity(0.0, material, branch=1) == 0.0
    assert theory.timoshenko_group_velocity(0.0, material, branch=2) == 0.0


def test_high_wavenumber_speeds(material):
    """At k r >> 1 the flexural branch travels at the shear speed, the shear branch at the bar speed."""
    k = 1e4 / material.radius
    shear_speed = math.sqrt(_alpha_g_a(material) / material.mass_per_length)
    bar_speed = material.axial_wave_speed
    assert theory.timoshenko_shear_speed(material) == pytest.approx(shear_speed, rel=1e-14)
    for branch, speed in ((1, shear_speed), (2, bar_speed)):
        assert theory.timoshenko_frequency(k, material, branch) / k == pytest.approx(speed, rel=1e-6)
        assert theory.timoshenko_group_velocity(k, material, branch) == pytest.approx(speed, rel=1e-6)
    # the corrections are O(1 / (k r)^2): at k r = 10 still visible
    k = 10.0 / material.radius
    assert abs(theory.timoshenko_group_velocity(k, material, 1) / shear_speed - 1.0) > 1e-4


@pytest.mark.parametrize("branch", [1, 2])
def test_group_velocity_against_finite_difference(material, branch):
    k = np.geomspace(1.0, 1e6, 25)
    step = 1e-4 * k
    difference = (theory.timoshenko_frequency(k + step, material, branch)
                  - theory.timoshenko_frequency(k - step, material, branch)) / (2 * step)
    roundoff = 1e-15 * theory.timoshenko_frequency(k, material, branch) / step   # near the shear cut-off
    speed = theory.timoshenko_group_velocity(k, material, branch)
    assert np.all(np.abs(speed - difference) <= 1e-6 * np.abs(speed) + roundoff)


@pytest.mark.parametrize("k, frequency_gap, speed_gap", [(585.0, 0.07, 0.13), (1065.0, 0.19, 0.32)])
def test_the_issues_spaghetti_numbers(material, k, frequency_gap, speed_gap):
    """Below Euler-Bernoulli at k = 585 /m: 7 % in frequency, 13 % in group velocity; at 1065 /m 19 %, 32 %."""
    frequency = theory.timoshenko_frequency(k, material) / theory.euler_bernoulli_frequency(k, material)
    speed = theory.timoshenko_group_velocity(k, material) / theory.euler_bernoulli_group_velocity(k, material)
    assert 1.0 - frequency == pytest.approx(frequency_gap, abs=0.005)
    assert 1.0 - speed == pytest.approx(speed_gap, abs=0.005)


def _discrete_pinned_beam(material, length: float, n_cells: int, n_modes: int) -> np.ndarray:
    """Frequencies [rad/s] (n_modes, 2) of a staggered finite-difference Timoshenko beam with pinned ends
    (w on the N + 1 nodes, w = 0 at the ends; psi on the N cells; no moment at the end nodes), each
    eigenvector assigned to the mode n whose sin / cos pair it lies in."""
    h = length / n_cells
    n_w, n_psi = n_cells - 1, n_cells
    shear = np.zeros((n_cells, n_w + n_psi))             # (w_{j+1} - w_j) / h - psi_j per cell
    for j in range(n_cells):
        if j < n_w:
            shear[j, j] += 1.0 / h
        if j >= 1:
            shear[j, j - 1] -= 1.0 / h
        shear[j, n_w + j] = -1.0
    bend = np.zeros((n_w, n_w + n_psi))                  # (psi_i - psi_{i-1}) / h per interior node
    for i in range(n_w):
        bend[i, n_w + i + 1], bend[i, n_w + i] = 1.0 / h, -1.0 / h
    stiffness = _alpha_g_a(material) * h * shear.T @ shear + material.bending_stiffness * h * bend.T @ bend
    mass = np.concatenate([np.full(n_w, material.mass_per_length * h),
                           np.full(n_psi, material.density * material.second_moment * h)])
    omega2, vectors = eigh(stiffness, np.diag(mass))
    nodes, centres = np.arange(1, n_cells), np.arange(n_cells) + 0.5
    out = np.zeros((n_modes, 2))
    for n in range(1, n_modes + 1):
        sine = np.concatenate([np.sin(n * math.pi * nodes / n_cells), np.zeros(n_psi)])
        cosine = np.concatenate([np.zeros(n_w), np.cos(n * math.pi * centres / n_cells)])
        basis = np.stack([sine / np.linalg.norm(sine), cosine / np.linalg.norm(cosine)], axis=1)
        residual = np.linalg.norm(vectors - basis @ (basis.T @ vectors), axis=0) / np.linalg.norm(vectors, axis=0)
        inside = np.flatnonzero(residual < 1e-6)
        assert inside.size == 2, f"mode {n}: {inside.size} eigenvectors in its sin / cos pair"
        out[n - 1] = np.sqrt(np.sort(omega2[inside]))
    return out


@pytest.mark.parametrize("slenderness", [20.0, 343.0])
def test_pinned_pinned_modes_against_a_discrete_beam(material, slenderness):
    """Modes n = 1..8 on both branches within 0.2 % of a 300-cell beam (its O((k h)^2) error is below that)."""
    length = slenderness * material.radius
    closed = theory.timoshenko_pinned_frequencies(material, 8, length)
    assert closed.shape == (8, 2)
    discrete = _discrete_pinned_beam(material, length, 300, 8)
    np.testing.assert_allclose(discrete, closed, rtol=2e-3)
    euler_bernoulli = material.bending_constant * (np.arange(1, 9) * math.pi / length) ** 2
    if slenderness < 100:   # where shear matters, the check can tell Timoshenko from Euler-Bernoulli
        assert np.all(np.abs(euler_bernoulli[3:] / discrete[3:, 0] - 1.0) > 0.05)
    assert np.all(closed[:, 1] > theory.timoshenko_cutoff_frequency(material))


def test_pinned_frequencies_default_length_and_errors(material):
    k = np.arange(1, 4) * math.pi / material.length
    np.testing.assert_allclose(theory.timoshenko_pinned_frequencies(material, 3)[:, 0],
                               theory.timoshenko_frequency(k, material), rtol=1e-15)
    with pytest.raises(ParameterError, match="n_modes"):
        theory.timoshenko_pinned_frequencies(material, 0)
    with pytest.raises(ParameterError, match="branch"):
        theory.timoshenko_frequency(1.0, material, branch=3)
    with pytest.raises(ParameterError, match="wavenumber"):
        theory.timoshenko_group_velocity(-1.0, material)


@pytest.mark.parametrize("slenderness", [5.0, 30.0, 300.0])
def test_cantilever_tip_deflection_against_the_beam_equations(material, slenderness):
    """Static Timoshenko cantilever (w = psi = 0 at the clamp, no moment and shear force P at the tip) solved
    by collocation; its tip deflection against P L^3 / (3 EI) + P L / (alpha G A)."""
    load, length = 1e-3, slenderness * material.radius
    ei, kga = material.bending_stiffness, _alpha_g_a(material)

    def rhs(x, y):   # y = (w, w', psi, psi')
        return np.vstack([y[1], y[3], y[3], -kga * (y[1] - y[2]) / ei])

    def ends(start, tip):
        return np.array([start[0], start[2], tip[3], kga * (tip[1] - tip[2]) / load - 1.0])

    x = np.linspace(0.0, length, 11)
    solution = solve_bvp(rhs, ends, x, np.zeros((4, x.size)), tol=1e-10)
    assert solution.success
    closed = theory.cantilever_tip_deflection(load, material, length)
    assert solution.sol(length)[0] == pytest.approx(closed, rel=1e-8)
    bending = load * length ** 3 / (3 * ei)
    assert closed / bending - 1.0 == pytest.approx(3 * ei / (kga * length ** 2), rel=1e-12)
    if slenderness <= 5:
        assert closed / bending > 1.05          # the shear term is not negligible: the check can fail
    assert theory.cantilever_tip_deflection(load, material) == pytest.approx(
        load * material.length ** 3 / (3 * ei) + load * material.length / kga, rel=1e-14)
