"""The paper's analytic predictions; SI units.

Time scales (text around Eq. 6) and their ratios; critical curves kappa_c(Tw) of Eqs. 3-5 and
the pure-torsion yield twist; the binary-fracture line (Eq. 7) and its onset twist; quench
scalings lambda ~ v^(-1/4), N ~ v^(1/4) (Fig. 2d,e) and the energy-density estimates E_K, E_P.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .fracture import critical_curvature, yield_twist_density
from ..errors import ParameterError, require_nonnegative, require_positive
from .material import Material


def twist_front_time(material: Material, distance: float) -> float:
    """T_theta^0 = distance / c_theta: an undamped zero-twist-stress front crossing distance [m] [s]."""
    return require_nonnegative("distance", distance, "m") / material.twist_wave_speed


def twist_diffusion_time(material: Material, distance: float) -> float:
    """T_theta^l = b l^2 / c_theta^2: the damped twist front crossing distance l [m] [s]."""
    length = require_nonnegative("distance", distance, "m")
    return material.twist_damping * length ** 2 / material.twist_wave_speed ** 2


def twist_dissipation_time(material: Material) -> float:
    """T_theta^diss = L / c_theta: twist has dissipated after this time [s] (for b near pi c_theta / L)."""
    return material.length / material.twist_wave_speed


def bending_wavenumber(min_fragment_length: float) -> float:
    """k_0 = 2 pi / lambda, the largest wavenumber the minimum fragment length allows [1/m]."""
    return 2.0 * math.pi / require_positive("min_fragment_length", min_fragment_length, "m")


def bending_group_speed(material: Material, wavenumber: float) -> float:
    """Group speed 2 k sqrt(EI / rho A) of flexural waves of wavenumber k [1/m] [m/s]."""
    return 2.0 * require_positive("wavenumber", wavenumber, "1/m") * material.bending_constant


def bending_packet_time(material: Material, min_fragment_length: float,
                        distance: float | None = None) -> float:
    """T_b^0 (distance = lambda, the default) or the bound T_k0^l (distance l) [s]: the time a
    bending wave packet at k_0 = 2 pi / lambda takes to travel the distance [m]."""
    distance = min_fragment_length if distance is None else distance
    speed = bending_group_speed(material, bending_wavenumber(min_fragment_length))
    return require_nonnegative("distance", distance, "m") / speed


# =======================================================================================
# Critical-stress curves (Eqs. 3-5) against total twist Tw, and pure-torsion yield.
#
# The rod is assumed in a steady state with uniform twist density Tw / L. Beyond the
# pure-torsion yield twist (|Tw| > yield_twist) twist alone exceeds sigma_c and no curvature
# is critical: critical_curve returns NaN there (it does not raise), so that a curve can be
# drawn over any twist grid.
# =======================================================================================

#: The paper's C = max post-fracture curvature / kappa_c (text before Eq. 7).
PAPER_C = 1.5
#: Quench reference point: lambda_0 = 3 cm measured at v_0 = 3 mm/s, zero twist [m], [m/s].
REFERENCE_FRAGMENT_LENGTH = 0.03
REFERENCE_SPEED = 3e-3


def _finite_array(name: str, values, unit: str) -> np.ndarray:
    """values as a float array; ParameterError unless all finite."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite ({unit}), got {values!r}")
    return array


def _require_C(C: float) -> float:
    """C as a float; ParameterError unless C > 1 (Eq. 7 needs sqrt(C^2 - 1))."""
    C = float(C)
    if not np.isfinite(C) or C <= 1.0:
        raise ParameterError(f"C must be > 1 (finite), got {C!r}")
    return C


def yield_twist(material: Material, sigma_c: float | None = None, criterion: str = "paper") -> float:
    """Pure-torsion yield twist Tw_yield = yield_twist_density * L [rad] (about 2 pi for spaghetti)."""
    return yield_twist_density(sigma_c, material, criterion) * material.length


def critical_curve(twist, material: Material, sigma_c: float | None = None,
                   criterion: str = "paper") -> np.ndarray:
    """kappa_c [1/m] against total twist Tw [rad] (any shape, same shape out) for Eq. 3 ("paper"),
    Eq. 4 ("von_mises") or Eq. 5 ("principal"); NaN where |Tw| exceeds the yield twist."""
    twist = _finite_array("twist", twist, "rad")
    tw_yield = yield_twist(material, sigma_c, criterion)
    inside = np.abs(twist) <= tw_yield
    kappa = np.full(twist.shape, np.nan)
    density = twist[inside] / material.length
    kappa[inside] = [critical_curvature(sigma_c, tw, material, criterion) for tw in density.ravel()]
    return kappa


# =======================================================================================
# Binary fracture (Eq. 7): after the first fracture twist dissipates and the curvature
# reaches C kappa_c; no second fracture if E^2 r^2 C^2 kappa_c^2 / 4 < sigma_c^2. Eliminating
# sigma_c with Eq. 3 gives kappa_c < Tw / (sqrt(2) L (1 + nu) sqrt(C^2 - 1)), a straight line
# in the (Tw, kappa_c) plane independent of sigma_c. It meets the Eq. 3 ellipse at
# Tw* = Tw_yield sqrt(C^2 - 1) / C (about 269 degrees for spaghetti with C = 1.5).
# =======================================================================================


def binary_curvature_limit(twist, material: Material, C: float = PAPER_C) -> np.ndarray:
    """Eq. 7 right-hand side Tw / (sqrt(2) L (1 + nu) sqrt(C^2 - 1)) [1/m] for |Tw| [rad] (any shape)."""
    twist = np.abs(_finite_array("twist", twist, "rad"))
    C = _require_C(C)
    return twist / (np.sqrt(2.0) * material.length * (1.0 + material.poisson_ratio) * np.sqrt(C * C - 1.0))


def is_binary(kappa_c, twist, material: Material, C: float = PAPER_C) -> np.ndarray:
    """Eq. 7 predicate: True where a first fracture at kappa_c [1/m] and Tw [rad] leaves two pieces (broadcast shape)."""
    kappa_c = np.abs(_finite_array("kappa_c", kappa_c, "1/m"))
    return kappa_c < binary_curvature_limit(twist, material, C)


def binary_onset_twist(material: Material, sigma_c: float | None = None, C: float = PAPER_C,
                       criterion: str = "paper") -> float:
    """Smallest twist Tw [rad] at which the Eq. 7 line meets the critical curve (binary fracture above it)."""
    C = _require_C(C)
    tw_yield = yield_twist(material, sigma_c, criterion)

    def gap(tw: float) -> float:
        kappa = critical_curvature(sigma_c, tw / material.length, material, criterion)
        return kappa - float(binary_curvature_limit(tw, material, C))

    # gap(0) = kappa_c(0) > 0 and gap(Tw_yield) = -line < 0; each critical curve decreases in Tw
    return brentq(gap, 0.0, tw_yield, xtol=1e-12 * tw_yield, rtol=1e-12)


# =======================================================================================
# Time-scale comparisons (Eq. 6 and the text around it). The twist front T_theta^0, the
# damped twist front T_theta^l and the bending packet times come from the functions above;
# these are the paper's closed-form ratios between them.
# =======================================================================================


def _poisson_factor(material: Material) -> float:
    """[1 / (2 (1 + nu))]^(1/2) = sqrt(mu / E), the factor of Eq. 6."""
    return math.sqrt(1.0 / (2.0 * (1.0 + material.poisson_ratio)))


def front_time_ratio(material: Material, min_fragment_length: float) -> float:
    """Eq. 6a: T_b^0 / T_theta^0 = lambda_0 / (2 pi r) [1 / (2 (1 + nu))]^(1/2) (dimensionless; lambda_0 [m])."""
    lam = require_positive("min_fragment_length", min_fragment_length, "m")
    return lam / (2.0 * math.pi * material.radius) * _poisson_factor(material)


def diffusion_time_ratio_bound(material: Material, min_fragment_length: float, distance: float,
                               twist_damping: float | None = None) -> float:
    """Eq. 6b: lower bound of T_b^l / T_theta^l for travel distance l [m] (dimensionless).

    With twist_damping None the paper's critical b = pi c_theta / L is used, giving
    L lambda_0 / (2 pi^2 l r) [1 / (2 (1 + nu))]^(1/2); with b [1/s] given, the bound is
    T_k0^l / (b l^2 / c_theta^2) = lambda_0 c_theta^2 / (2 pi r l b) sqrt(rho / E).
    """
    lam = require_positive("min_fragment_length", min_fragment_length, "m")
    ell = require_positive("distance", distance, "m")
    if twist_damping is None:
        return material.length * lam / (2.0 * math.pi ** 2 * ell * material.radius) * _poisson_factor(material)
    b = require_positive("twist_damping", twist_damping, "1/s")
    c_theta = material.twist_wave_speed
    return lam * c_theta ** 2 / (2.0 * math.pi * material.radius * ell * b) / material.axial_wave_speed


def dissipation_time_ratio(material: Material, min_fragment_length: float) -> float:
    """T_theta^diss / T_b^0 = (L / c_theta) / ((lambda_0^2 / 2 pi r) sqrt(rho / E)) (dimensionless; paper: about 2)."""
    return twist_dissipation_time(material) / bending_packet_time(material, min_fragment_length)


def time_scales(material: Material, min_fragment_length: float | None = None) -> dict[str, float]:
    """The paper's time scales [s] and ratios for lambda_0 [m] (default: the material's, else 3 cm), as a flat dict."""
    if min_fragment_length is None:
        min_fragment_length = material.min_fragment_length or REFERENCE_FRAGMENT_LENGTH
    lam = require_positive("min_fragment_length", min_fragment_length, "m")
    half = material.length / 2.0
    return {
        "min_fragment_length_m": lam,
        "twist_front_time_s": twist_front_time(material, lam),
        "bending_packet_time_s": bending_packet_time(material, lam),
        "twist_dissipation_time_s": twist_dissipation_time(material),
        "twist_diffusion_time_half_length_s": twist_diffusion_time(material, half),
        "bending_packet_time_half_length_s": bending_packet_time(material, lam, half),
        "front_time_ratio": front_time_ratio(material, lam),
        "diffusion_time_ratio_bound_half_length": diffusion_time_ratio_bound(material, lam, half),
        "diffusion_time_ratio_bound_half_length_material_b":
            diffusion_time_ratio_bound(material, lam, half, material.twist_damping)
            if material.twist_damping > 0 else math.inf,
        "dissipation_time_ratio": dissipation_time_ratio(material, lam),
    }


# =======================================================================================
# Quench (Fig. 2d,e): lambda ~ v^(-1/4) from balancing the overdamped force F ~ v against the
# bending energy density of mode k (~ k^4), with k ~ 1 / lambda; N ~ 1 / lambda (Grady) gives
# N ~ v^(1/4). The prefactor of N is not fixed by the paper: by default rodbreak takes
# N_0 = L / lambda_0, i.e. N(v) lambda(v) = L (the most pieces no shorter than lambda; an
# upper bound: the paper measures fewer than 3 pieces at 1 mm/s). Pass a measured N_0.
# =======================================================================================


def _positive_array(name: str, values, unit: str) -> np.ndarray:
    """values as a float array; ParameterError unless all finite and > 0."""
    array = _finite_array(name, values, unit)
    if np.any(array <= 0.0):
        raise ParameterError(f"{name} must be > 0 {unit}, got {values!r}")
    return array


def quench_fragment_length(speed, reference_length: float = REFERENCE_FRAGMENT_LENGTH,
                           reference_speed: float = REFERENCE_SPEED) -> np.ndarray:
    """lambda(v) = lambda_0 (v / v_0)^(-1/4) [m] for quench speeds v [m/s] (any shape)."""
    speed = _positive_array("speed", speed, "m/s")
    lam0 = require_positive("reference_length", reference_length, "m")
    v0 = require_positive("reference_speed", reference_speed, "m/s")
    return lam0 * (speed / v0) ** -0.25


def quench_fragment_number(speed, reference_number: float | None = None, *, length: float = 0.24,
                           reference_length: float = REFERENCE_FRAGMENT_LENGTH,
                           reference_speed: float = REFERENCE_SPEED) -> np.ndarray:
    """N(v) = N_0 (v / v_0)^(1/4) for speeds v [m/s] (any shape); N_0 defaults to length / reference_length [m / m]."""
    speed = _positive_array("speed", speed, "m/s")
    if reference_number is None:
        reference_number = require_positive("length", length, "m") / require_positive(
            "reference_length", reference_length, "m")
    n0 = require_positive("reference_number", reference_number)
    v0 = require_positive("reference_speed", reference_speed, "m/s")
    return n0 * (speed / v0) ** 0.25


def kinetic_energy_density(material: Material, speed) -> np.ndarray:
    """E_K = rho A v^2 / 2 [J/m] for end speeds v [m/s] (any shape)."""
    speed = _finite_array("speed", speed, "m/s")
    return 0.5 * material.mass_per_length * speed ** 2


def bending_energy_density(material: Material, curvature) -> np.ndarray:
    """E_P = EI kappa^2 [J/m] for curvature kappa [1/m] (any shape): the paper's estimate (twice the elastic EI kappa^2 / 2)."""
    curvature = _finite_array("curvature", curvature, "1/m")
    return material.bending_stiffness * curvature ** 2


def kinetic_to_bending_ratio(material: Material, speed, curvature) -> np.ndarray:
    """E_K / E_P = rho A v^2 / (2 EI kappa^2) for v [m/s], kappa [1/m] (broadcast); inertia matters when not << 1."""
    return kinetic_energy_density(material, speed) / bending_energy_density(material, curvature)


# =======================================================================================
# The sudden release of a uniformly curved rod (Audoly and Neukirch, PRL 95, 095505, 2005).
#
# A semi-infinite rod of uniform curvature kappa0, at rest, freed at s = 0 (no moment, no shear
# force): the curvature obeys the beam equation kappa_tt + c_b^2 kappa_ssss = 0, c_b =
# sqrt(EI / rho A), with kappa(0, t) = kappa_s(0, t) = 0. By Laplace transform in t, with
# E = erfc(e^{i pi / 4} eta / 2), eta = s / sqrt(c_b t):
#     kappa / kappa0 = f(eta) = 1 - Re E + Im E,
# which rises from 0 at the free end to its largest value 1.428 at eta^2 = 4 pi, then tends to 1.
# =======================================================================================

#: where the similarity profile is largest: eta^2 = s^2 / (c_b t) = 4 pi
RELEASE_PEAK_ETA = math.sqrt(4.0 * math.pi)


def release_curvature_ratio(eta) -> np.ndarray:
    """kappa / kappa0 of the released uniformly curved rod at similarity variable eta = s / sqrt(c_b t) >= 0 (broadcast)."""
    from scipy.special import erfc

    eta = np.asarray(eta, dtype=float)
    if np.any(eta < 0.0) or not np.all(np.isfinite(eta)):
        raise ParameterError("eta must be finite and >= 0")
    e = erfc(np.exp(0.25j * math.pi) * eta / 2.0)
    return 1.0 - e.real + e.imag


#: the largest curvature ratio after the release, f(sqrt(4 pi)) = 1.4279
RELEASE_PEAK_RATIO = float(release_curvature_ratio(RELEASE_PEAK_ETA))


def release_peak_position(material: Material, time) -> np.ndarray:
    """Distance from the freed end of the curvature peak, sqrt(4 pi c_b t) [m], at times t [s] (broadcast)."""
    time = np.asarray(time, dtype=float)
    return RELEASE_PEAK_ETA * np.sqrt(material.bending_constant * np.maximum(time, 0.0))


def release_peak_time(material: Material, distance) -> np.ndarray:
    """Time [s] at which the curvature peak is `distance` [m] from the freed end, d^2 / (4 pi c_b)."""
    distance = np.asarray(distance, dtype=float)
    return distance ** 2 / (RELEASE_PEAK_ETA ** 2 * material.bending_constant)


# =======================================================================================
# Axial impact (Gladden, Handzy, Belmonte and Villermaux, PRL 94, 035503, 2005).
# =======================================================================================

def impact_stress(material: Material, speed) -> np.ndarray:
    """Compressive stress sqrt(E rho) V [Pa] behind the axial wave of an end struck at speed V [m/s] (before buckling)."""
    return math.sqrt(material.youngs_modulus * material.density) * np.asarray(speed, dtype=float)


def impact_load(material: Material, speed) -> np.ndarray:
    """Axial compressive force P = A sqrt(E rho) V [N] behind the impact wave (broadcast in V [m/s])."""
    return material.area * impact_stress(material, speed)


def buckling_wavelength(material: Material, load) -> np.ndarray:
    """Wavelength 2 pi sqrt(2 EI / P) [m] of the fastest-growing buckling mode of a rod under axial force P [N]:
    w_tt = -(EI k^4 - P k^2) w / (rho A) grows fastest at k^2 = P / (2 EI)."""
    load = np.asarray(load, dtype=float)
    return 2.0 * math.pi * np.sqrt(2.0 * material.bending_stiffness / load)


def buckling_growth_rate(material: Material, load) -> np.ndarray:
    """Growth rate P / (2 sqrt(EI rho A)) [1/s] of the fastest buckling mode under axial force P [N]."""
    return np.asarray(load, dtype=float) / (2.0 * math.sqrt(material.bending_stiffness * material.mass_per_length))


# =======================================================================================
# Timoshenko beams (Timoshenko, Phil. Mag. 41, 744, 1921; Graff, Wave Motion in Elastic Solids,
# 1975, sec. 3.4; Han, Benaroya and Wei, J. Sound Vib. 225, 935, 1999).
#
# With shear stiffness alpha G A and rotary inertia rho I, the deflection w and the section's
# rotation psi obey rho A w_tt = alpha G A (w'' - psi') and rho I psi_tt = E I psi'' +
# alpha G A (w' - psi). A plane wave of wavenumber k has Omega = omega^2 on the roots of
#     a Omega^2 - b Omega + c = 0,  a = rho I / (alpha G A),  b = 1 + k^2 (I / A) (1 + E / (alpha G)),
#     c = (E I / rho A) k^4,
# whose discriminant is b^2 - 4 a c = 1 + 2 s k^2 + (I / A)^2 (1 - E / (alpha G))^2 k^4 > 0 with
# s = (I / A) (1 + E / (alpha G)). Branch 1 (flexural) starts as Euler-Bernoulli's k^2 sqrt(EI / rho A)
# and its speeds tend to the shear speed sqrt(alpha G / rho); branch 2 (shear) starts at the cut-off
# sqrt(alpha G A / (rho I)) and tends to the bar speed sqrt(E / rho). Between pinned ends (w = 0,
# E I psi' = 0) the modes are w = sin(n pi x / L), psi = cos(n pi x / L) exactly, so the frequency
# equation is the dispersion relation at k_n = n pi / L on both branches.
# =======================================================================================


def timoshenko_shear_coefficient(poisson_ratio: float) -> float:
    """Shear coefficient alpha = 6 (1 + nu) / (7 + 6 nu) of a solid circular section (0.886 at nu = 0.3)."""
    nu = float(poisson_ratio)
    if not math.isfinite(nu) or not (-1.0 < nu <= 0.5):
        raise ParameterError(f"poisson_ratio must be in (-1, 0.5], got {poisson_ratio!r}")
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def _shear_stiffness(material: Material, shear_coefficient: float | None) -> float:
    """alpha G A [N], alpha the circular section's unless given."""
    alpha = (timoshenko_shear_coefficient(material.poisson_ratio) if shear_coefficient is None
             else require_positive("shear_coefficient", shear_coefficient))
    return alpha * material.shear_modulus * material.area


def _wavenumbers(wavenumber) -> np.ndarray:
    """k as a float array; ParameterError unless all finite and >= 0."""
    k = _finite_array("wavenumber", wavenumber, "1/m")
    if np.any(k < 0.0):
        raise ParameterError(f"wavenumber must be >= 0 1/m, got {wavenumber!r}")
    return k


def _require_branch(branch: int) -> int:
    """branch as an int; ParameterError unless 1 (flexural) or 2 (shear)."""
    if branch not in (1, 2):
        raise ParameterError(f"branch must be 1 (flexural) or 2 (shear), got {branch!r}")
    return int(branch)


def _timoshenko_roots(k: np.ndarray, material: Material, branch: int, shear_coefficient: float | None):
    """(Omega = omega^2 [rad^2/s^2], dOmega/dk [rad^2 s^-2 m]) of the dispersion relation at k [1/m]."""
    gyration2 = material.second_moment / material.area
    shear = _shear_stiffness(material, shear_coefficient)
    ratio = material.stretch_stiffness / shear                          # E / (alpha G)
    a = material.density * material.second_moment / shear
    b = 1.0 + gyration2 * (1.0 + ratio) * k ** 2
    c = material.bending_constant ** 2 * k ** 4
    root = np.sqrt(1.0 + 2.0 * gyration2 * (1.0 + ratio) * k ** 2 + (gyration2 * (1.0 - ratio)) ** 2 * k ** 4)
    omega2 = 2.0 * c / (b + root) if branch == 1 else (b + root) / (2.0 * a)
    db, dc = 2.0 * gyration2 * (1.0 + ratio) * k, 4.0 * material.bending_constant ** 2 * k ** 3
    slope = (dc - db * omega2) / root if branch == 1 else (db * omega2 - dc) / root
    return omega2, slope


def timoshenko_frequency(wavenumber, material: Material, branch: int = 1, *,
                         shear_coefficient: float | None = None) -> np.ndarray:
    """Angular frequency [rad/s] of a bending wave of wavenumber k >= 0 [1/m] (any shape) on the
    Timoshenko branch 1 (flexural) or 2 (shear); shear_coefficient alpha defaults to the circular section's."""
    omega2, _ = _timoshenko_roots(_wavenumbers(wavenumber), material, _require_branch(branch), shear_coefficient)
    return np.sqrt(omega2)


def timoshenko_group_velocity(wavenumber, material: Material, branch: int = 1, *,
                              shear_coefficient: float | None = None) -> np.ndarray:
    """Group velocity d omega / dk [m/s] of Timoshenko branch 1 or 2 at k >= 0 [1/m] (any shape; 0 at k = 0)."""
    k = _wavenumbers(wavenumber)
    omega2, slope = _timoshenko_roots(k, material, _require_branch(branch), shear_coefficient)
    omega = np.sqrt(omega2)
    return np.divide(slope, 2.0 * omega, out=np.zeros_like(omega), where=omega > 0.0)


def timoshenko_cutoff_frequency(material: Material, *, shear_coefficient: float | None = None) -> float:
    """Cut-off sqrt(alpha G A / (rho I)) [rad/s] of the shear branch (its frequency at k = 0)."""
    return math.sqrt(_shear_stiffness(material, shear_coefficient) / (material.density * material.second_moment))


def timoshenko_shear_speed(material: Material, *, shear_coefficient: float | None = None) -> float:
    """sqrt(alpha G / rho) [m/s]: the speed the flexural branch tends to at large k."""
    return math.sqrt(_shear_stiffness(material, shear_coefficient) / material.mass_per_length)


def euler_bernoulli_frequency(wavenumber, material: Material) -> np.ndarray:
    """omega = k^2 sqrt(EI / rho A) [rad/s] of a flexural wave of wavenumber k >= 0 [1/m] (any shape)."""
    return _wavenumbers(wavenumber) ** 2 * material.bending_constant


def euler_bernoulli_group_velocity(wavenumber, material: Material) -> np.ndarray:
    """c_g = 2 k sqrt(EI / rho A) [m/s] of a flexural wave of wavenumber k >= 0 [1/m] (any shape)."""
    return 2.0 * _wavenumbers(wavenumber) * material.bending_constant


def timoshenko_pinned_frequencies(material: Material, n_modes: int, length: float | None = None, *,
                                  shear_coefficient: float | None = None) -> np.ndarray:
    """Angular frequencies [rad/s] of modes n = 1..n_modes of a pinned-pinned Timoshenko beam of length
    [m] (default the material's), shape (n_modes, 2): column 0 the flexural, column 1 the shear branch."""
    if int(n_modes) != n_modes or n_modes < 1:
        raise ParameterError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    length = material.length if length is None else require_positive("length", length, "m")
    k = np.arange(1, int(n_modes) + 1) * math.pi / length
    return np.stack([timoshenko_frequency(k, material, branch, shear_coefficient=shear_coefficient)
                     for branch in (1, 2)], axis=1)


def cantilever_tip_deflection(load: float, material: Material, length: float | None = None, *,
                              shear_coefficient: float | None = None) -> float:
    """Tip deflection P L^3 / (3 EI) + P L / (alpha G A) [m] of a Timoshenko cantilever under an end load P [N]
    (length [m] defaults to the material's)."""
    load = float(load)
    if not math.isfinite(load):
        raise ParameterError(f"load must be finite (N), got {load!r}")
    length = material.length if length is None else require_positive("length", length, "m")
    return (load * length ** 3 / (3.0 * material.bending_stiffness)
            + load * length / _shear_stiffness(material, shear_coefficient))
