"""Bench fits: radius (calipers), density (weighing), E (Euler buckling), mu (torsion pendulum), nu.

Each result is an Estimate whose errors come from the fit or the sample scatter and from the
inputs (radius, pendulum inertia), carried to first order by the `uncertainties` package.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit
from uncertainties import UFloat

from ...errors import ParameterError, require_positive
from .checks import positive_array, same_size, sample_stderr
from .estimates import RADIUS_SOURCE, Estimate, as_estimate, independent, named_source, relative, with_error

STANDARD_GRAVITY = 9.80665          # g [m/s^2]
TAN_ROOT = 4.493409457909064        # first positive root of tan x = x (fixed-pinned buckling)
EFFECTIVE_LENGTH_FACTORS = {        # K in P = pi^2 E I / (K l)^2
    "pinned-pinned": 1.0,
    "fixed-free": 2.0,
    "fixed-fixed": 0.5,
    "fixed-pinned": math.pi / TAN_ROOT,   # 0.6992
}


def mean_estimate(samples: np.ndarray, label: str, unit: str) -> Estimate:
    """Mean of samples (n,) [unit], its standard error std / sqrt(n) an unshared source; residuals about it."""
    if samples.size < 2:
        raise ParameterError(f"{label} needs at least 2 samples for a standard error, got {samples.size}")
    mean = float(np.mean(samples))
    sem = float(np.std(samples, ddof=1) / math.sqrt(samples.size))
    return Estimate.of(independent(mean, sem, label), samples.size, unit, residuals=samples - mean)


def through_origin_fit(x: np.ndarray, y: np.ndarray, sigma: np.ndarray | None, label: str,
                       unit: str) -> Estimate:
    """Least-squares slope [unit] of y = s x (n,); stderr absolute from sigma (n,), else from the scatter."""
    if sigma is None and x.size < 2:
        raise ParameterError(f"{label} needs at least 2 samples (or given standard errors), got {x.size}")
    weight = 1.0 if sigma is None else 1.0 / sigma ** 2
    start = float(np.sum(weight * x * y) / np.sum(weight * x * x))
    popt, pcov = curve_fit(lambda xx, s: s * xx, x, y, p0=[start], sigma=sigma,
                           absolute_sigma=sigma is not None, jac=lambda xx, s: xx[:, None])
    slope = float(popt[0])
    quantity = independent(slope, math.sqrt(max(pcov[0, 0], 0.0)), label)
    return Estimate.of(quantity, x.size, unit, residuals=y - slope * x, covariance=pcov)


def at_radius(scatter: Estimate, radius: UFloat, power: float) -> UFloat:
    """A result [unit] computed at the nominal radius, carried to the uncertain radius as r^power."""
    return scatter.quantity * relative(radius) ** power


# --- radius and density ---------------------------------------------------------------------

def radius_from_diameters(diameters, source: str = RADIUS_SOURCE) -> Estimate:
    """Radius [m] = mean caliper diameter (n,) [m] / 2, stderr std / (2 sqrt n) under the named error source."""
    d = positive_array("diameters", diameters, "m")
    if d.size < 2:
        raise ParameterError(f"diameters needs at least 2 samples for a standard error, got {d.size}")
    r = d / 2.0
    mean = float(np.mean(r))
    sem = float(np.std(r, ddof=1) / math.sqrt(r.size))
    return Estimate.of(mean + sem * named_source(source), r.size, "m", residuals=r - mean)


def density_from_weighing(masses, lengths, radius, radius_stderr: float = 0.0) -> Estimate:
    """Density [kg/m^3] of weighed cylinders: mean of m / (pi r^2 l) over masses (n,) [kg] and lengths (n,) [m],
    the sample scatter (std / sqrt n) and the radius error (rho ~ r^-2) as sources; residuals per sample."""
    m = positive_array("masses", masses, "kg")
    l = positive_array("lengths", lengths, "m")
    same_size("lengths", l, m.size)
    r = with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    per_sample = m / (math.pi * r.value ** 2 * l)
    scatter = mean_estimate(per_sample, "weighing scatter", "kg/m^3")
    return Estimate.of(at_radius(scatter, r.quantity, -2), m.size, "kg/m^3", residuals=scatter.residuals)


# --- Young's modulus from Euler buckling -----------------------------------------------------

def effective_length_factor(end_conditions: str | float) -> float:
    """K of Euler buckling P = pi^2 E I / (K l)^2 for named end conditions ('pinned-pinned' 1, 'fixed-free' 2,
    'fixed-fixed' 0.5, 'fixed-pinned' 0.699; 'clamped' = fixed, 'hinged' = pinned) or a given K > 0."""
    if not isinstance(end_conditions, str):
        return require_positive("end_conditions (effective-length factor K)", end_conditions)
    key = re.sub(r"[\s_/]+", "-", end_conditions.strip().lower())
    key = key.replace("clamped", "fixed").replace("hinged", "pinned")
    parts = key.split("-")
    if len(parts) == 2:
        for candidate in (key, f"{parts[1]}-{parts[0]}"):
            if candidate in EFFECTIVE_LENGTH_FACTORS:
                return EFFECTIVE_LENGTH_FACTORS[candidate]
    raise ParameterError(f"end_conditions must be one of {sorted(EFFECTIVE_LENGTH_FACTORS)} or an "
                         f"effective-length factor K > 0, got {end_conditions!r}")


@dataclass(frozen=True, eq=False)
class BucklingFit:
    """E from Euler buckling on a scale, m g = pi^2 E I / (K l)^2, I = pi r^4 / 4.

    youngs_modulus [Pa]: from the least-squares slope S of m against 1/l^2 through the origin
    (slope [kg m^2], residuals (n,) [kg]), errors of the fit and of the radius (E ~ r^-4);
    per_sample (n,) [Pa]: E of each sample; per_sample_mean [Pa]: their mean with the sample
    scatter (std / sqrt n, the paper's way) and the radius as sources.
    """

    youngs_modulus: Estimate
    per_sample_mean: Estimate
    per_sample: np.ndarray
    slope: Estimate
    effective_length_factor: float
    gravity: float
    lengths: np.ndarray
    masses: np.ndarray


def youngs_modulus_from_buckling(lengths, masses, radius, radius_stderr: float = 0.0,
                                 end_conditions: str | float = "pinned-pinned",
                                 gravity: float = STANDARD_GRAVITY, mass_stderr=None) -> BucklingFit:
    """E [Pa] from sample lengths l (n,) [m] and scale masses at buckling m (n,) [kg], radius [m] (float with
    radius_stderr, or an Estimate); mass_stderr [kg] (scalar or (n,)) weights the fit and makes its error absolute,
    otherwise the fit error comes from the scatter. gravity g [m/s^2]."""
    l = positive_array("lengths", lengths, "m")
    m = positive_array("masses", masses, "kg")
    same_size("masses", m, l.size)
    r = with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    g = require_positive("gravity", gravity, "m/s^2")
    k = effective_length_factor(end_conditions)
    sigma = sample_stderr("mass_stderr", mass_stderr, l.size, "kg")
    slope = through_origin_fit(1.0 / l ** 2, m, sigma, "buckling fit", "kg m^2")
    second_moment = math.pi * r.quantity ** 4 / 4.0
    to_modulus = g * k ** 2 / (math.pi ** 2 * second_moment)         # E = S to_modulus [Pa / (kg m^2)]
    youngs = Estimate.of(slope.quantity * to_modulus, l.size, "Pa")
    per_sample = m * l ** 2 * to_modulus.nominal_value
    scatter = mean_estimate(per_sample, "buckling scatter", "Pa")
    mean = Estimate.of(at_radius(scatter, r.quantity, -4), l.size, "Pa", residuals=scatter.residuals)
    return BucklingFit(youngs, mean, per_sample, slope, k, g, l, m)


# --- shear modulus from torsion-pendulum frequencies ----------------------------------------

@dataclass(frozen=True, eq=False)
class PendulumFit:
    """mu from a torsion pendulum, omega^2 = mu J / (I_0 l), J = pi r^4 / 2.

    shear_modulus [Pa]: from the least-squares slope T = mu J / I_0 of omega^2 against 1/l through
    the origin (slope [m/s^2], residuals (n,) [rad^2/s^2]), errors of the fit, of I_0 and of the
    radius (mu ~ r^-4); per_sample (n,) [Pa] and per_sample_mean [Pa] as for buckling.
    """

    shear_modulus: Estimate
    per_sample_mean: Estimate
    per_sample: np.ndarray
    slope: Estimate
    lengths: np.ndarray
    angular_frequencies: np.ndarray


def shear_modulus_from_pendulum(lengths, angular_frequencies, moment_of_inertia, radius,
                                inertia_stderr: float = 0.0, radius_stderr: float = 0.0,
                                frequency_stderr=None) -> PendulumFit:
    """mu [Pa] from rod lengths l (n,) [m] and undamped angular frequencies omega (n,) [rad/s] (DecayFit.
    natural_frequency) with pendulum inertia I_0 [kg m^2] and radius r [m] (floats with stderrs, or Estimates);
    frequency_stderr [rad/s] (scalar or (n,)) weights the fit of omega^2 and makes its error absolute."""
    l = positive_array("lengths", lengths, "m")
    omega = positive_array("angular_frequencies", angular_frequencies, "rad/s")
    same_size("angular_frequencies", omega, l.size)
    inertia = with_error(moment_of_inertia, inertia_stderr, "moment_of_inertia", "kg m^2", None)
    require_positive("moment_of_inertia", inertia.value, "kg m^2")
    r = with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    sigma_omega = sample_stderr("frequency_stderr", frequency_stderr, l.size, "rad/s")
    sigma = None if sigma_omega is None else 2.0 * omega * sigma_omega
    slope = through_origin_fit(1.0 / l, omega ** 2, sigma, "pendulum fit", "m/s^2")
    polar_moment = math.pi * r.quantity ** 4 / 2.0
    shear = Estimate.of(slope.quantity * inertia.quantity / polar_moment, l.size, "Pa")
    per_sample = omega ** 2 * l * inertia.value / polar_moment.nominal_value
    scatter = mean_estimate(per_sample, "pendulum scatter", "Pa")
    mean = at_radius(scatter, r.quantity, -4) * relative(inertia.quantity)
    return PendulumFit(shear, Estimate.of(mean, l.size, "Pa", residuals=scatter.residuals), per_sample, slope,
                       l, omega)


def modulus_estimate(quantity, name: str) -> Estimate:
    """The Estimate of a modulus [Pa] given as a fit result, an Estimate or a number."""
    if isinstance(quantity, BucklingFit):
        return quantity.youngs_modulus
    if isinstance(quantity, PendulumFit):
        return quantity.shear_modulus
    return as_estimate(quantity, name, "Pa")


def poisson_ratio_from_moduli(youngs_modulus, shear_modulus) -> Estimate:
    """nu = E / (2 mu) - 1 from E and mu [Pa] (Estimates or numbers), first order with their covariance
    (shared sources such as the radius, which cancels in E / mu when both used the same one)."""
    e = modulus_estimate(youngs_modulus, "youngs_modulus")
    mu = modulus_estimate(shear_modulus, "shear_modulus")
    require_positive("youngs_modulus", e.value, "Pa")
    require_positive("shear_modulus", mu.value, "Pa")
    return Estimate.of(e.quantity / (2.0 * mu.quantity) - 1.0, min(e.n, mu.n), "")
