"""Closed-form planar Euler elastica, pinned-pinned, first mode; SI units.

The rod of length L is loaded by a compressive end force P along the chord; its ends are
moment-free inflection points. With the elliptic parameter m = k^2 (k = sin(phi_0 / 2),
phi_0 the end angle) and K = K(m), E = E(m) the complete elliptic integrals:

    d / L          = 2 E / K - 1            (end-to-end distance over length)
    kappa_max L    = 4 k K                  (curvature at the midpoint)
    P L^2 / (EI)   = 4 K^2                  (load factor; pi^2 at m = 0, Euler's load)
    U L / (EI)     = 8 K (E - (1 - m) K)    (bending energy)

With v = 2 K s / L - K in [-K, K] and sn, cn, dn = ellipj(v, m), the shape is

    x = (L / 2K) (2 (E(am v | m) + E) - (v + K)),   y = (k L / K) cn v,
    phi = -2 arcsin(k sn v),                    kappa = (4 k K / L) cn v,

so that EI kappa = P y (the bending moment of a pinned elastica is the load times the
deflection). The rod runs from (0, 0) to (d, 0) and bulges to +y; phi is the usual
counter-clockwise tangent angle, and the curvature is signed positive where the rod turns
clockwise (towards the chord, as everywhere on this first mode): kappa = -dphi/ds >= 0.
For m above M_FIGURE_EIGHT (~0.8261, end angle ~130.7 deg) d < 0: the ends have passed
each other. Differences that cancel near m -> 0 (K - E, E - (1 - m) K) are evaluated
with Carlson's symmetric integrals, so small deflections keep full relative accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipj, ellipk, elliprd, elliprf

from ..errors import ParameterError, require_positive

#: Largest parameter m used by the solvers (K(M_MAX) ~ 19.7, kappa_max L ~ 79).
M_MAX = 1.0 - 2.0 ** -53


def _k_minus_e(m: float) -> float:
    """K(m) - E(m), accurate also for m -> 0 (Carlson: (m / 3) R_D(0, 1 - m, 1))."""
    return m / 3.0 * float(elliprd(0.0, 1.0 - m, 1.0))


def _e_minus_mc_k(m: float) -> float:
    """E(m) - (1 - m) K(m), accurate also for m -> 0 (m (R_F - R_D / 3))."""
    return m * float(elliprf(0.0, 1.0 - m, 1.0) - elliprd(0.0, 1.0 - m, 1.0) / 3.0)


def _gap_ratio(m: float) -> float:
    """1 - d/L = 2 (K - E) / K, well conditioned for small m (dimensionless)."""
    return 2.0 * _k_minus_e(m) / float(ellipk(m))


def _incomplete_e(sn: np.ndarray, cn: np.ndarray, m: float) -> np.ndarray:
    """E(am v | m) from sn v, cn v, for |am v| <= pi/2 (Carlson form; shape of sn).

    Used instead of scipy.special.ellipeinc(am, m), which jumps at isolated arguments
    (scipy issue #19498; e.g. an error of 0.094 at m = 0.163, phi ~ 1.2885).
    """
    x, y = cn * cn, 1.0 - m * sn * sn
    return sn * elliprf(x, y, 1.0) - (m / 3.0) * sn ** 3 * elliprd(x, y, 1.0)


def _check_length(length: float) -> float:
    """Return length as float or raise ParameterError unless finite and > 0 [m]."""
    return require_positive("length", length, "m")


@dataclass(frozen=True)
class Elastica:
    """Pinned-pinned first-mode elastica of arc length `length` [m] and elliptic parameter m = k^2 in [0, 1)."""

    length: float
    m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _check_length(self.length))
        m = float(self.m)
        if not math.isfinite(m) or not (0.0 <= m < 1.0):
            raise ParameterError(f"m must be in [0, 1), got {m!r}")
        object.__setattr__(self, "m", m)

    @property
    def k(self) -> float:
        """Elliptic modulus k = sqrt(m) = sin(end_angle / 2) (dimensionless)."""
        return math.sqrt(self.m)

    @property
    def quarter_period(self) -> float:
        """K(m), the complete elliptic integral of the first kind (dimensionless)."""
        return float(ellipk(self.m))

    @property
    def end_distance_ratio(self) -> float:
        """d / L = 2 E(m) / K(m) - 1 (dimensionless; negative beyond the figure eight)."""
        return 1.0 - _gap_ratio(self.m)

    @property
    def end_distance(self) -> float:
        """End-to-end distance d [m]."""
        return self.length * self.end_distance_ratio

    @property
    def kappa_max(self) -> float:
        """Maximum curvature, at s = L / 2: 4 k K / L [1/m]."""
        return 4.0 * self.k * self.quarter_period / self.length

    @property
    def load_factor(self) -> float:
        """Dimensionless compressive end load P L^2 / (EI) = 4 K(m)^2."""
        return 4.0 * self.quarter_period ** 2

    @property
    def end_angle(self) -> float:
        """Tangent angle at s = 0, phi_0 = 2 arcsin(k) [rad]."""
        return 2.0 * math.asin(self.k)

    @property
    def max_deflection(self) -> float:
        """Largest distance from the chord, y(L / 2) = k L / K [m]."""
        return self.k * self.length / self.quarter_period

    def end_force(self, bending_stiffness: float) -> float:
        """Compressive end force P = 4 K^2 EI / L^2 [N] for bending stiffness EI [N m^2]."""
        ei = require_positive("bending_stiffness", bending_stiffness, "N m^2")
        return self.load_factor * ei / self.length ** 2

    def energy(self, bending_stiffness: float) -> float:
        """Bending energy 1/2 EI int kappa^2 ds = 8 EI K (E - (1 - m) K) / L [J]."""
        ei = require_positive("bending_stiffness", bending_stiffness, "N m^2")
        return 8.0 * ei * self.quarter_period * _e_minus_mc_k(self.m) / self.length

    def shape(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x [m], y [m], tangent_angle [rad], curvature [1/m]) at arc lengths s [m] in [0, L]; same shape as s."""
        s = np.asarray(s, dtype=float)
        length = self.length
        if not np.all(np.isfinite(s)) or np.any(s < -1e-12 * length) or np.any(s > length * (1 + 1e-12)):
            raise ParameterError(f"s must lie in [0, length={length:g} m], got values in "
                                 f"[{np.min(s, initial=np.inf):g}, {np.max(s, initial=-np.inf):g}]")
        s = np.clip(s, 0.0, length)
        m, k, kk = self.m, self.k, self.quarter_period
        v = 2.0 * kk * s / length - kk
        sn, cn, _dn, _am = ellipj(v, m)
        x = length / (2.0 * kk) * (2.0 * (_incomplete_e(sn, cn, m) + ellipe(m)) - (v + kk))
        y = k * length / kk * cn
        angle = -2.0 * np.arcsin(k * sn)
        curvature = 4.0 * k * kk / length * cn
        return x, y, angle, curvature


def solve_end_distance(end_distance: float, length: float) -> Elastica:
    """The elastica of length L [m] whose ends are end_distance [m] apart, 0 < d < L."""
    length = _check_length(length)
    d = float(end_distance)
    if not math.isfinite(d) or not (0.0 < d < length):
        raise ParameterError(f"end_distance must be in (0, length={length:g} m), got {d!r}")
    gap = (length - d) / length
    m = brentq(lambda mm: _gap_ratio(mm) - gap, 0.0, M_MAX, xtol=1e-300, rtol=4 * np.finfo(float).eps,
               maxiter=500)
    return Elastica(length, m)


def solve_max_curvature(kappa_max: float, length: float) -> Elastica:
    """The elastica of length L [m] with midpoint curvature kappa_max [1/m] > 0."""
    length = _check_length(length)
    kappa = require_positive("kappa_max", kappa_max, "1/m")
    target = kappa * length
    top = 4.0 * math.sqrt(M_MAX) * float(ellipk(M_MAX))
    if target >= top:
        raise ParameterError(f"kappa_max must be in (0, {top / length:g} 1/m) for length={length:g} m "
                             f"(kappa_max L < {top:.4g}), got {kappa!r}")
    m = brentq(lambda mm: 4.0 * math.sqrt(mm) * float(ellipk(mm)) - target, 0.0, M_MAX,
               xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return Elastica(length, m)


def solve_load(force: float, bending_stiffness: float, length: float) -> Elastica:
    """The elastica of length L [m], stiffness EI [N m^2] under compressive end force [N] > pi^2 EI / L^2."""
    length = _check_length(length)
    ei = require_positive("bending_stiffness", bending_stiffness, "N m^2")
    p = float(force)
    critical = math.pi ** 2 * ei / length ** 2
    top = 4.0 * float(ellipk(M_MAX)) ** 2 * ei / length ** 2
    if not math.isfinite(p) or p <= critical:
        raise ParameterError(f"force must be > pi^2 EI / L^2 = {critical:g} N (Euler's critical load; "
                             f"below it the rod stays straight), got {p!r}")
    if p >= top:
        raise ParameterError(f"force must be < {top:g} N (P L^2 / EI < {4.0 * float(ellipk(M_MAX)) ** 2:.4g}, "
                             f"the largest representable elastica), got {p!r}")
    target = 0.5 * math.sqrt(p * length ** 2 / ei)
    m = brentq(lambda mm: float(ellipk(mm)) - target, 0.0, M_MAX,
               xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return Elastica(length, m)


#: m at which d = 0 (the ends touch; 2 E(m) = K(m)), end angle ~130.7 deg.
M_FIGURE_EIGHT = float(brentq(lambda mm: 2.0 * float(ellipe(mm)) - float(ellipk(mm)), 0.5, 0.95,
                              xtol=1e-16, rtol=4 * np.finfo(float).eps))
