"""Tests of the closed-form pinned-pinned Euler elastica (rodbreak.solvers.planar_elastica)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from rodbreak.solvers.planar_elastica import (M_FIGURE_EIGHT, Elastica, solve_end_distance, solve_load,
                                              solve_max_curvature)
from rodbreak.errors import ParameterError
from rodbreak.model.material import spaghetti

L = 0.24
EI = spaghetti().bending_stiffness
M_VALUES = [1e-6, 0.01, 0.163, 0.5, 0.8, 0.95, 0.999]


# --- small-deflection limits -------------------------------------------------------------

@pytest.mark.parametrize("m", [1e-4, 3e-4, 1e-3, 3e-3, 1e-2])
def test_small_deflection_expansions(m):
    """d/L = 1 - m - m^2/8 + O(m^3), P L^2/EI = pi^2 (1 + m/2 + 11 m^2/32) + O(m^3), kappa L = 2 pi k (1 + m/4)
    + O(m^2.5), deflection (2 k L / pi)(1 - m/4) + O(m^2), energy (EI pi^2 m / L)(1 + 3 m/8) + O(m^2); each
    remainder bounded by its next series coefficient (1/16, 2.62, 2 pi 9/64, 5/64, 7/32) with a little room."""
    e = Elastica(L, m)
    assert abs(e.end_distance_ratio - (1 - m - m ** 2 / 8)) < 0.07 * m ** 3
    assert abs(e.load_factor - math.pi ** 2 * (1 + m / 2 + 11 * m ** 2 / 32)) < 2.7 * m ** 3
    assert abs(e.kappa_max * L - 2 * math.pi * math.sqrt(m) * (1 + m / 4)) < 0.95 * m ** 2.5
    # linear buckling mode y = A sin(pi s / L) with A = 2 k L / pi and energy EI pi^2 m / L, and their
    # first corrections
    assert abs(e.max_deflection / (2 * math.sqrt(m) * L / math.pi) - (1 - m / 4)) < 0.1 * m ** 2
    assert abs(e.energy(EI) / (EI * math.pi ** 2 * m / L) - (1 + 3 * m / 8)) < 0.25 * m ** 2


def test_tiny_m_keeps_relative_accuracy():
    """No cancellation as m -> 0: the energy ~ m down to m = 1e-300, and the end distance solver recovers
    m = g (1 - g/8) from gaps 1 - d/L = g down to 2^-52 (exact in floats at L = 1 m; cancellation would
    cost a relative eps / g)."""
    for g in (2.0 ** -20, 2.0 ** -40, 2.0 ** -52):
        assert 1.0 - (1.0 - g) == g
        assert solve_end_distance(1.0 - g, 1.0).m == pytest.approx(g * (1 - g / 8), rel=1e-12)
    for m in (1e-300, 1e-100, 1e-20):
        e = Elastica(L, m)
        assert e.energy(EI) == pytest.approx(EI * math.pi ** 2 * m / L, rel=1e-12)
        assert e.load_factor == pytest.approx(math.pi ** 2, rel=1e-12)


def test_straight_rod_m_zero():
    e = Elastica(L, 0.0)
    assert e.end_distance == L and e.kappa_max == 0.0 and e.energy(EI) == 0.0
    assert e.end_force(EI) == pytest.approx(math.pi ** 2 * EI / L ** 2, rel=1e-15)
    x, y, angle, curvature = e.shape(np.linspace(0, L, 7))
    np.testing.assert_allclose(x, np.linspace(0, L, 7), atol=1e-16)
    assert np.all(y == 0) and np.all(angle == 0) and np.all(curvature == 0)


def test_known_values():
    """Figure eight (d = 0) at end angle 130.71 deg; at m = 1/2, Legendre's relation gives U L/EI = 2 pi."""
    assert math.degrees(2 * math.asin(math.sqrt(M_FIGURE_EIGHT))) == pytest.approx(130.71, abs=0.01)
    assert Elastica(L, M_FIGURE_EIGHT).end_distance == pytest.approx(0.0, abs=1e-15)
    assert Elastica(L, 0.5).energy(EI) == pytest.approx(2 * math.pi * EI / L, rel=1e-14)
    assert Elastica(L, 0.9).end_distance < 0  # ends have passed each other


# --- solvers ------------------------------------------------------------------------------

@pytest.mark.parametrize("ratio", [1 - 1e-14, 1 - 1e-9, 0.999, 0.9, 0.5, 0.1, 1e-6])
def test_solve_end_distance(ratio):
    e = solve_end_distance(ratio * L, L)
    assert abs(e.end_distance_ratio - ratio) < 1e-13
    assert 0 < e.m < M_FIGURE_EIGHT


@pytest.mark.parametrize("m", M_VALUES)
def test_round_trips(m):
    """The solvers (brentq to 4 eps) invert the closed forms to rounding; m itself only to the
    conditioning eps / m of d and P near Euler's load (d / L ~ 1 - m, P ~ 1 + m / 2)."""
    eps = np.finfo(float).eps
    e = Elastica(L, m)
    if e.end_distance > 0:
        back = solve_end_distance(e.end_distance, L)
        assert back.end_distance == pytest.approx(e.end_distance, rel=1e-13)
        assert back.m == pytest.approx(m, rel=max(1e-13, 8 * eps / m))
    back = solve_max_curvature(e.kappa_max, L)
    assert back.kappa_max == pytest.approx(e.kappa_max, rel=1e-13)
    assert back.m == pytest.approx(m, rel=1e-13)
    back = solve_load(e.end_force(EI), EI, L)
    assert back.end_force(EI) == pytest.approx(e.end_force(EI), rel=1e-13)
    assert back.m == pytest.approx(m, rel=max(1e-13, 16 * eps / m))


def test_solver_against_ode():
    """Shooting the ODE EI phi'' = -P sin(phi) from the solved end angle lands at the solved end distance."""
    e = solve_end_distance(0.17, L)
    lam = e.end_force(EI) / EI
    sol = solve_ivp(lambda s, q: [q[1], -lam * math.sin(q[0]), math.cos(q[0]), math.sin(q[0])],
                    [0, L], [e.end_angle, 0.0, 0.0, 0.0], rtol=1e-12, atol=1e-14, dense_output=True)
    phi, dphi, x, y = sol.y[:, -1]
    assert x == pytest.approx(0.17, abs=1e-9) and y == pytest.approx(0.0, abs=1e-9)
    assert phi == pytest.approx(-e.end_angle, abs=1e-8)
    assert -sol.sol(L / 2)[1] == pytest.approx(e.kappa_max, rel=1e-8)


def test_bad_input_raises():
    with pytest.raises(ParameterError, match=r"end_distance must be in \(0, length=0.24 m\)"):
        solve_end_distance(0.3, L)
    for bad in (0.0, L, -0.01, float("nan")):
        with pytest.raises(ParameterError, match="end_distance"):
            solve_end_distance(bad, L)
    with pytest.raises(ParameterError, match="length"):
        solve_end_distance(0.1, -1.0)
    for bad in (0.0, -1.0, float("inf"), 1e6):
        with pytest.raises(ParameterError, match="kappa_max"):
            solve_max_curvature(bad, L)
    critical = math.pi ** 2 * EI / L ** 2
    for bad in (0.5 * critical, critical, -1.0):
        with pytest.raises(ParameterError, match="Euler's critical load"):
            solve_load(bad, EI, L)
    with pytest.raises(ParameterError, match="bending_stiffness"):
        solve_load(2 * critical, 0.0, L)
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ParameterError, match=r"m must be in \[0, 1\)"):
            Elastica(L, bad)
    with pytest.raises(ParameterError, match="s must lie in"):
        Elastica(L, 0.3).shape(np.array([0.0, 1.1 * L]))
    with pytest.raises(ParameterError, match="bending_stiffness"):
        Elastica(L, 0.3).energy(-1.0)


# --- shape ---------------------------------------------------------------------------------

@pytest.mark.parametrize("m", M_VALUES)
def test_shape_geometry(m):
    """Also a regression test: scipy ellipeinc jumps at one grid point of m = 0.163 (scipy #19498)."""
    e = Elastica(L, m)
    n = 20001
    s = np.linspace(0, L, n)
    h = s[1] - s[0]
    x, y, angle, curvature = e.shape(s)
    assert x.shape == y.shape == angle.shape == curvature.shape == s.shape
    # endpoints
    assert (x[0], y[0]) == pytest.approx((0.0, 0.0), abs=1e-15)
    assert (x[-1], y[-1]) == pytest.approx((e.end_distance, 0.0), abs=1e-14)
    assert angle[0] == pytest.approx(e.end_angle, abs=1e-12)
    # unit speed, and the tangent direction matches the tangent angle (central differences)
    dx, dy = (x[2:] - x[:-2]) / (2 * h), (y[2:] - y[:-2]) / (2 * h)
    np.testing.assert_allclose(np.hypot(dx, dy), 1.0, atol=1e-9 * (1 + e.kappa_max * L) ** 2)
    np.testing.assert_allclose(dx, np.cos(angle[1:-1]), atol=1e-9 * (1 + e.kappa_max * L) ** 2)
    np.testing.assert_allclose(dy, np.sin(angle[1:-1]), atol=1e-9 * (1 + e.kappa_max * L) ** 2)
    # signed curvature = -d(tangent angle)/ds, positive on the +y bulge
    dphi = (angle[2:] - angle[:-2]) / (2 * h)
    np.testing.assert_allclose(-dphi, curvature[1:-1], atol=1e-7 * e.kappa_max)
    assert np.all(y >= -1e-15) and np.all(curvature >= -1e-12)
    # maximum curvature and deflection at the midpoint, ends moment-free
    assert np.argmax(curvature) == n // 2 and np.argmax(y) == n // 2
    assert curvature[n // 2] == pytest.approx(e.kappa_max, rel=1e-13)
    assert y[n // 2] == pytest.approx(e.max_deflection, rel=1e-13)
    assert abs(curvature[0]) < 1e-12 * max(e.kappa_max, 1) and abs(curvature[-1]) < 1e-12 * max(e.kappa_max, 1)
    # mirror symmetry about s = L/2
    np.testing.assert_allclose(x + x[::-1], e.end_distance, atol=1e-13)
    np.testing.assert_allclose(y, y[::-1], atol=1e-13)


@pytest.mark.parametrize("m", M_VALUES)
def test_moment_balance(m):
    """EI kappa(s) = P y(s): the bending moment of a pinned elastica is the end load times the deflection."""
    e = Elastica(L, m)
    s = np.linspace(0, L, 101)
    _x, y, _angle, curvature = e.shape(s)
    np.testing.assert_allclose(EI * curvature, e.end_force(EI) * y, rtol=1e-12,
                               atol=1e-13 * EI * e.kappa_max)


@pytest.mark.parametrize("m", M_VALUES)
def test_energy_against_quadrature(m):
    e = Elastica(L, m)
    numeric, _err = quad(lambda s: 0.5 * EI * e.shape(np.array(s))[3] ** 2, 0, L, epsabs=0, epsrel=1e-13,
                         limit=200)
    assert e.energy(EI) == pytest.approx(numeric, rel=1e-13)


def test_energy_is_work_of_end_load():
    """dU/dd = -P: moving the ends together by dd takes work P dd (central difference in m)."""
    for m in (0.05, 0.4, 0.7):
        a, b = Elastica(L, m * (1 - 1e-6)), Elastica(L, m * (1 + 1e-6))
        du_dd = (b.energy(EI) - a.energy(EI)) / (b.end_distance - a.end_distance)
        # central difference: truncation ~1e-12, rounding ~eps / 2e-6 = 1e-10
        assert du_dd == pytest.approx(-Elastica(L, m).end_force(EI), rel=2e-9)


def test_shape_accepts_scalars_and_2d():
    e = Elastica(L, 0.3)
    out = e.shape(L / 2)
    assert all(np.shape(q) == () for q in out)
    assert out[1] == pytest.approx(e.max_deflection)
    grid = np.linspace(0, L, 12).reshape(3, 4)
    assert all(q.shape == (3, 4) for q in e.shape(grid))
