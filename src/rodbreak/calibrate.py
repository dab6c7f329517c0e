"""Material constants from raw bench measurements (paper Appendix), with first-order uncertainties.

Experiments: calipers (r), weighing (rho = m / (pi r^2 l)), Euler buckling on a scale (E), torsion
pendulum frequencies (mu), nu = E / (2 mu) - 1, pendulum decay (twist damping b); bench CSVs with
units in their headers ("length [cm]", parsed with pint), and measured fracture trials mapped to the
critical curvature kappa_c through statics.

Uncertainty model: an Estimate carries the signed first-order contributions ("components",
partial derivative times standard error) of independent error sources; its stderr is their root
sum square. Estimates that share a source are correlated through it: the caliper radius (source
"radius") enters E ~ r^-4, mu ~ r^-4 and rho ~ r^-2, so nu = E / (2 mu) - 1, where it cancels,
is propagated covariance-aware by chain rule on the components (covariance(a, b) = sum of products).
"""

from __future__ import annotations

import math
import re
import uuid
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.optimize import curve_fit
from scipy.signal import find_peaks

from .material import Material, ParameterError, require_nonnegative, require_positive
from .units import check_expression
from .statics import StaticsError, loaded_equilibrium

STANDARD_GRAVITY = 9.80665          # g [m/s^2]
RADIUS_SOURCE = "radius"            # error-source name of a caliper radius given as a float
TAN_ROOT = 4.493409457909064        # first positive root of tan x = x (fixed-pinned buckling)
EFFECTIVE_LENGTH_FACTORS = {        # K in P = pi^2 E I / (K l)^2
    "pinned-pinned": 1.0,
    "fixed-free": 2.0,
    "fixed-fixed": 0.5,
    "fixed-pinned": math.pi / TAN_ROOT,   # 0.6992
}
MAX_ROD_INERTIA_FRACTION = 0.1      # rod twist inertia rho J l / 3 allowed against I_0 (pendulum model)
TRIAL_COLUMNS = ("twist_rad", "end_distance_m", "n_fragments", "speed_m_s", "kappa_c_per_m")


# --- estimates and first-order propagation --------------------------------------------------

def new_source(label: str) -> str:
    """A unique error-source name 'label:xxxxxxxx' (for errors not shared with other estimates)."""
    return f"{label}:{uuid.uuid4().hex[:8]}"


@dataclass(frozen=True, eq=False)
class Estimate:
    """A calibrated quantity: value and standard error [unit], from n measurements.

    components: signed first-order contributions [unit] of independent error sources (stderr is
    their root sum square; a bare stderr becomes one unshared source); estimates sharing a source
    are correlated. residuals (n,) [data unit] and covariance (p, p) of the fit, where from a fit.
    """

    value: float
    stderr: float = 0.0
    n: int = 1
    unit: str = ""
    components: Mapping[str, float] = field(default_factory=dict)
    residuals: np.ndarray | None = field(default=None, repr=False)
    covariance: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        value = float(self.value)
        if not math.isfinite(value):
            raise ParameterError(f"value must be finite, got {self.value!r}")
        stderr = require_nonnegative("stderr", self.stderr, self.unit)
        components = {str(k): float(v) for k, v in dict(self.components).items() if v != 0.0}
        if components:
            stderr = math.sqrt(sum(c * c for c in components.values()))
        elif stderr > 0.0:
            components = {new_source("independent"): stderr}
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "stderr", stderr)
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "components", components)

    @property
    def relative_error(self) -> float:
        """stderr / |value| (inf for a zero value with an error)."""
        if self.value == 0.0:
            return 0.0 if self.stderr == 0.0 else math.inf
        return self.stderr / abs(self.value)

    def __float__(self) -> float:
        return self.value

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.value:.6g} ± {self.stderr:.2g}{unit} (n={self.n})"


def measured(value: float, stderr: float = 0.0, source: str | None = None, unit: str = "",
             n: int = 1) -> Estimate:
    """An input Estimate whose error belongs to the named source (shared by every estimate using it)."""
    stderr = require_nonnegative("stderr", stderr, unit)
    components = {source: stderr} if (source is not None and stderr > 0.0) else {}
    return Estimate(value, stderr, n, unit, components)


def as_estimate(quantity, name: str, unit: str = "") -> Estimate:
    """An Estimate as given, or an exact one (no error) for a plain number."""
    if isinstance(quantity, Estimate):
        return quantity
    try:
        value = float(quantity)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or an Estimate [{unit}], got {quantity!r}") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite [{unit}], got {quantity!r}")
    return Estimate(value, 0.0, 1, unit)


def _with_error(quantity, stderr: float, name: str, unit: str, source: str) -> Estimate:
    """An Estimate as given, or a number with its stderr assigned to the named source."""
    if isinstance(quantity, Estimate):
        if stderr:
            raise ParameterError(f"{name}_stderr must be 0 when {name} is an Estimate (it has its own error)")
        return quantity
    return measured(as_estimate(quantity, name, unit).value, stderr, source, unit)


def propagate(value: float, partials: Sequence[tuple[float, Estimate]], unit: str = "",
              n: int = 1) -> Estimate:
    """First-order propagation: the Estimate of f = value with partial derivatives df/dx for each input x."""
    components: dict[str, float] = {}
    for derivative, estimate in partials:
        for source, contribution in estimate.components.items():
            components[source] = components.get(source, 0.0) + float(derivative) * contribution
    return Estimate(value, 0.0, n, unit, components)


def covariance(a: Estimate, b: Estimate) -> float:
    """First-order covariance of two estimates through their shared error sources [unit_a unit_b]."""
    return float(sum(c * b.components.get(source, 0.0) for source, c in a.components.items()))


def correlation(a: Estimate, b: Estimate) -> float:
    """Correlation coefficient of two estimates (0 where either is exact)."""
    if a.stderr == 0.0 or b.stderr == 0.0:
        return 0.0
    return covariance(a, b) / (a.stderr * b.stderr)


def _fit_components(cov: np.ndarray, label: str) -> list[dict[str, float]]:
    """Per fit parameter, components over independent sources reproducing the covariance (p, p)."""
    cov = 0.5 * (cov + cov.T)
    eigenvalues, vectors = np.linalg.eigh(cov)
    factor = vectors * np.sqrt(np.clip(eigenvalues, 0.0, None))   # cov = factor factor^T
    sources = [new_source(f"{label}{k}") for k in range(cov.shape[0])]
    return [dict(zip(sources, row)) for row in factor]


# --- input checks -------------------------------------------------------------------------

def _positive_array(name: str, values, unit: str) -> np.ndarray:
    """values as a 1-D float array (n,), ParameterError unless all finite and > 0."""
    array = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if array.size == 0 or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ParameterError(f"{name} must be a non-empty array of finite values > 0 {unit}")
    return array


def _finite_array(name: str, values, unit: str) -> np.ndarray:
    """values as a 1-D float array (n,), ParameterError unless all finite."""
    array = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if array.size == 0 or not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be a non-empty array of finite values {unit}")
    return array


def _same_size(name: str, array: np.ndarray, size: int) -> None:
    """ParameterError unless array has the given size."""
    if array.size != size:
        raise ParameterError(f"{name} must have one value per sample ({size}), got {array.size}")


def _sample_stderr(name: str, stderr, size: int, unit: str) -> np.ndarray | None:
    """Per-sample standard errors (n,) from a scalar or array, or None for 'estimate from the scatter'."""
    if stderr is None:
        return None
    array = _positive_array(name, stderr, unit)
    if array.size == 1:
        array = np.full(size, array[0])
    _same_size(name, array, size)
    return array


def _mean_estimate(samples: np.ndarray, label: str, unit: str) -> Estimate:
    """Mean of samples (n,) with its standard error std / sqrt(n) as an unshared source; residuals about it."""
    if samples.size < 2:
        raise ParameterError(f"{label} needs at least 2 samples for a standard error, got {samples.size}")
    mean = float(np.mean(samples))
    sem = float(np.std(samples, ddof=1) / math.sqrt(samples.size))
    return Estimate(mean, 0.0, samples.size, unit, {new_source(label): sem},
                    residuals=samples - mean)


def _through_origin_fit(x: np.ndarray, y: np.ndarray, sigma: np.ndarray | None, label: str,
                        unit: str) -> Estimate:
    """Least-squares slope of y = s x (n,) by curve_fit; stderr absolute from sigma (n,), else from the scatter."""
    if sigma is None and x.size < 2:
        raise ParameterError(f"{label} needs at least 2 samples (or given standard errors), got {x.size}")
    weight = 1.0 if sigma is None else 1.0 / sigma ** 2
    start = float(np.sum(weight * x * y) / np.sum(weight * x * x))
    popt, pcov = curve_fit(lambda xx, s: s * xx, x, y, p0=[start], sigma=sigma,
                           absolute_sigma=sigma is not None, jac=lambda xx, s: xx[:, None])
    slope = float(popt[0])
    return Estimate(slope, 0.0, x.size, unit, {new_source(label): math.sqrt(max(pcov[0, 0], 0.0))},
                    residuals=y - slope * x, covariance=pcov)


# --- radius and density ---------------------------------------------------------------------

def radius_from_diameters(diameters, source: str = RADIUS_SOURCE) -> Estimate:
    """Radius [m] = mean caliper diameter (n,) [m] / 2, stderr std / (2 sqrt n) under the named error source."""
    d = _positive_array("diameters", diameters, "m")
    if d.size < 2:
        raise ParameterError(f"diameters needs at least 2 samples for a standard error, got {d.size}")
    r = d / 2.0
    mean = float(np.mean(r))
    sem = float(np.std(r, ddof=1) / math.sqrt(r.size))
    return Estimate(mean, 0.0, r.size, "m", {source: sem}, residuals=r - mean)


def density_from_weighing(masses, lengths, radius, radius_stderr: float = 0.0) -> Estimate:
    """Density [kg/m^3] of weighed cylinders: mean of m / (pi r^2 l) over masses (n,) [kg] and lengths (n,) [m],
    the sample scatter (std / sqrt n) and the radius error (rho ~ r^-2) as sources; residuals per sample."""
    m = _positive_array("masses", masses, "kg")
    l = _positive_array("lengths", lengths, "m")
    _same_size("lengths", l, m.size)
    r = _with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    per_sample = m / (math.pi * r.value ** 2 * l)
    scatter = _mean_estimate(per_sample, "weighing scatter", "kg/m^3")
    rho = scatter.value
    result = propagate(rho, [(1.0, scatter), (-2.0 * rho / r.value, r)], "kg/m^3", m.size)
    return Estimate(result.value, 0.0, m.size, "kg/m^3", result.components,
                    residuals=scatter.residuals)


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
    l = _positive_array("lengths", lengths, "m")
    m = _positive_array("masses", masses, "kg")
    _same_size("masses", m, l.size)
    r = _with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    g = require_positive("gravity", gravity, "m/s^2")
    k = effective_length_factor(end_conditions)
    sigma = _sample_stderr("mass_stderr", mass_stderr, l.size, "kg")
    slope = _through_origin_fit(1.0 / l ** 2, m, sigma, "buckling fit", "kg m^2")
    second_moment = math.pi * r.value ** 4 / 4.0
    to_modulus = g * k ** 2 / (math.pi ** 2 * second_moment)         # E = S to_modulus
    e_fit = slope.value * to_modulus
    youngs = propagate(e_fit, [(to_modulus, slope), (-4.0 * e_fit / r.value, r)], "Pa", l.size)
    per_sample = m * l ** 2 * to_modulus
    scatter = _mean_estimate(per_sample, "buckling scatter", "Pa")
    mean = propagate(scatter.value, [(1.0, scatter), (-4.0 * scatter.value / r.value, r)], "Pa", l.size)
    return BucklingFit(youngs, Estimate(mean.value, 0.0, l.size, "Pa", mean.components,
                                        residuals=scatter.residuals),
                       per_sample, slope, k, g, l, m)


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
    l = _positive_array("lengths", lengths, "m")
    omega = _positive_array("angular_frequencies", angular_frequencies, "rad/s")
    _same_size("angular_frequencies", omega, l.size)
    inertia = _with_error(moment_of_inertia, inertia_stderr, "moment_of_inertia", "kg m^2",
                          new_source("pendulum inertia"))
    require_positive("moment_of_inertia", inertia.value, "kg m^2")
    r = _with_error(radius, radius_stderr, "radius", "m", RADIUS_SOURCE)
    require_positive("radius", r.value, "m")
    sigma_omega = _sample_stderr("frequency_stderr", frequency_stderr, l.size, "rad/s")
    sigma = None if sigma_omega is None else 2.0 * omega * sigma_omega
    slope = _through_origin_fit(1.0 / l, omega ** 2, sigma, "pendulum fit", "m/s^2")
    polar_moment = math.pi * r.value ** 4 / 2.0
    mu = slope.value * inertia.value / polar_moment
    shear = propagate(mu, [(inertia.value / polar_moment, slope), (mu / inertia.value, inertia),
                           (-4.0 * mu / r.value, r)], "Pa", l.size)
    per_sample = omega ** 2 * l * inertia.value / polar_moment
    scatter = _mean_estimate(per_sample, "pendulum scatter", "Pa")
    mean = propagate(scatter.value, [(1.0, scatter), (scatter.value / inertia.value, inertia),
                                     (-4.0 * scatter.value / r.value, r)], "Pa", l.size)
    return PendulumFit(shear, Estimate(mean.value, 0.0, l.size, "Pa", mean.components,
                                       residuals=scatter.residuals), per_sample, slope, l, omega)


def poisson_ratio_from_moduli(youngs_modulus, shear_modulus) -> Estimate:
    """nu = E / (2 mu) - 1 from E and mu [Pa] (Estimates or numbers), first order with their covariance
    (shared sources such as the radius, which cancels in E / mu when both used the same one)."""
    e = _modulus_estimate(youngs_modulus, "youngs_modulus")
    mu = _modulus_estimate(shear_modulus, "shear_modulus")
    require_positive("youngs_modulus", e.value, "Pa")
    require_positive("shear_modulus", mu.value, "Pa")
    nu = e.value / (2.0 * mu.value) - 1.0
    return propagate(nu, [(1.0 / (2.0 * mu.value), e), (-e.value / (2.0 * mu.value ** 2), mu)], "",
                     min(e.n, mu.n))


def _modulus_estimate(quantity, name: str) -> Estimate:
    """The Estimate of a modulus [Pa] given as a fit result, an Estimate or a number."""
    if isinstance(quantity, BucklingFit):
        return quantity.youngs_modulus
    if isinstance(quantity, PendulumFit):
        return quantity.shear_modulus
    return as_estimate(quantity, name, "Pa")


# --- twist damping from a pendulum decay ------------------------------------------------------

def damped_oscillation(t, amplitude: float, decay_rate: float, angular_frequency: float,
                       phase: float, offset: float) -> np.ndarray:
    """theta(t) = A exp(-gamma t) cos(omega_d t + phi) + c for times t (n,) [s]; angles [rad]."""
    t = np.asarray(t, dtype=float)
    return amplitude * np.exp(-decay_rate * t) * np.cos(angular_frequency * t + phase) + offset


def damped_oscillation_jacobian(t, amplitude: float, decay_rate: float, angular_frequency: float,
                                phase: float, offset: float) -> np.ndarray:
    """Derivatives (n, 5) of damped_oscillation at times t (n,) [s] by (A, gamma, omega_d, phi, c)."""
    t = np.asarray(t, dtype=float)
    envelope = np.exp(-decay_rate * t)
    argument = angular_frequency * t + phase
    cosine, sine = envelope * np.cos(argument), envelope * np.sin(argument)
    return np.stack([cosine, -amplitude * t * cosine, -amplitude * t * sine, -amplitude * sine,
                     np.ones_like(t)], axis=1)


def _decay_guess(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Start (A, gamma, omega_d, phi, c) for a trace t (n,) [s] from 0, theta (n,): FFT peak, peak envelope, then
    a linear least-squares fit of A cos phi, A sin phi and c at those gamma, omega_d."""
    grid = np.linspace(t[0], t[-1], t.size)
    dt = grid[1] - grid[0]
    values = np.interp(grid, t, theta)
    centred = values - np.mean(values)
    n_fft = 8 * int(2 ** math.ceil(math.log2(t.size)))
    spectrum = np.abs(np.fft.rfft(centred * np.hanning(t.size), n=n_fft))
    k = int(np.argmax(spectrum[1:-1])) + 1
    a, b, c = np.log(spectrum[k - 1:k + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2.0 * b + c) if (a - 2.0 * b + c) != 0.0 else 0.0
    omega = 2.0 * math.pi * (k + shift) / (n_fft * dt)
    period = 2.0 * math.pi / omega
    distance = max(1, int(0.6 * period / dt))
    peaks = np.concatenate([find_peaks(centred, distance=distance)[0],
                            find_peaks(-centred, distance=distance)[0]])
    if peaks.size < 4:
        raise ParameterError(f"angles must record at least 2 oscillation periods (found {peaks.size} "
                             f"extrema): the trace is too short or overdamped for a decay fit")
    heights = np.abs(centred[peaks])
    keep = heights > 1e-3 * np.max(heights)
    gamma = -np.polyfit(grid[peaks][keep], np.log(heights[keep]), 1)[0]
    gamma = max(float(gamma), 1e-3 / (t[-1] - t[0]))
    envelope = np.exp(-gamma * t)
    basis = np.stack([envelope * np.cos(omega * t), envelope * np.sin(omega * t), np.ones_like(t)], axis=1)
    (p, q, offset), *_ = np.linalg.lstsq(basis, theta, rcond=None)
    return np.array([math.hypot(p, q), gamma, omega, math.atan2(-q, p), offset])


@dataclass(frozen=True, eq=False)
class DecayFit:
    """A fitted decay theta(t) = A exp(-gamma (t - t0)) cos(omega_d (t - t0) + phi) + c, t0 the first time.

    decay_rate gamma [1/s], angular_frequency omega_d [rad/s], amplitude A, phase phi, offset c
    [rad] as Estimates (correlated through the fit covariance (5, 5) in that order A, gamma,
    omega_d, phi, c); residuals (n,) [rad]; start_time t0 [s].
    """

    amplitude: Estimate
    decay_rate: Estimate
    angular_frequency: Estimate
    phase: Estimate
    offset: Estimate
    covariance: np.ndarray
    residuals: np.ndarray
    start_time: float

    @property
    def natural_frequency(self) -> Estimate:
        """Undamped omega_0 = sqrt(omega_d^2 + gamma^2) [rad/s] (the omega of omega^2 = mu J / (I_0 l))."""
        wd, g = self.angular_frequency.value, self.decay_rate.value
        w0 = math.hypot(wd, g)
        return propagate(w0, [(wd / w0, self.angular_frequency), (g / w0, self.decay_rate)], "rad/s",
                         self.residuals.size)

    @property
    def damping_ratio(self) -> float:
        """gamma / omega_0 (1 at critical damping)."""
        return self.decay_rate.value / self.natural_frequency.value

    @property
    def quality_factor(self) -> float:
        """Q = omega_0 / (2 gamma)."""
        return self.natural_frequency.value / (2.0 * self.decay_rate.value)

    def model(self, times) -> np.ndarray:
        """Fitted angle (n,) [rad] at times (n,) [s]."""
        return damped_oscillation(np.asarray(times, dtype=float) - self.start_time, self.amplitude.value,
                                  self.decay_rate.value, self.angular_frequency.value,
                                  self.phase.value, self.offset.value)


def fit_damped_oscillation(times, angles, angle_stderr=None) -> DecayFit:
    """Fit theta(t) = A exp(-gamma t) cos(omega_d t + phi) + c (curve_fit) to a recorded trace: times (n,) [s],
    angles (n,) [rad]; start from an FFT peak and the peak envelope; angle_stderr [rad] (scalar or (n,))
    makes the errors absolute, otherwise they come from the residual scatter."""
    t = _finite_array("times", times, "s")
    theta = _finite_array("angles", angles, "rad")
    _same_size("angles", theta, t.size)
    if t.size < 10 or np.any(np.diff(t) <= 0.0):
        raise ParameterError(f"times must be strictly increasing with at least 10 samples, got {t.size}")
    sigma = _sample_stderr("angle_stderr", angle_stderr, t.size, "rad")
    tau = t - t[0]
    start = _decay_guess(tau, theta)
    popt, pcov = curve_fit(damped_oscillation, tau, theta, p0=start, sigma=sigma,
                           absolute_sigma=sigma is not None, jac=damped_oscillation_jacobian)
    if popt[0] < 0.0:                                   # A cos(x + phi) = -A cos(x + phi + pi)
        popt[0], popt[3] = -popt[0], popt[3] + math.pi
        flip = np.diag([-1.0, 1.0, 1.0, 1.0, 1.0])
        pcov = flip @ pcov @ flip
    popt[3] = (popt[3] + math.pi) % (2.0 * math.pi) - math.pi
    if not np.all(np.isfinite(pcov)):
        raise ParameterError("angles do not determine the five decay parameters (singular fit); "
                             "record a longer trace")
    parts = _fit_components(pcov, "decay fit ")
    units = ("rad", "1/s", "rad/s", "rad", "rad")
    estimates = [Estimate(float(v), 0.0, t.size, u, c) for v, u, c in zip(popt, units, parts)]
    residuals = theta - damped_oscillation(tau, *popt)
    return DecayFit(*estimates, covariance=pcov, residuals=residuals, start_time=float(t[0]))


def _decay_rate_estimate(decay) -> Estimate:
    """gamma [1/s] from a DecayFit, an Estimate or a number."""
    return decay.decay_rate if isinstance(decay, DecayFit) else as_estimate(decay, "decay_rate", "1/s")


def twist_damping_from_pendulum(decay_rate, moment_of_inertia, density, radius, length) -> Estimate:
    """Twist damping b [1/s] of paper Eq. 1b from a torsion pendulum's decay rate gamma [1/s] (or its DecayFit).

    Model: the damping term 4 b rho I omega_3 = 2 b rho J dtheta/dt is a torque per length along the
    rod; with the rod's inertia small against the pendulum's I_0 [kg m^2] and the twist angle
    growing linearly from the clamp, theta(s) = Theta s / l, the dissipated power is
    2 b rho J Theta_t^2 l / 3, so I_0 Theta_tt + (2 b rho J l / 3) Theta_t + (mu J / l) Theta = 0 and
    gamma = b rho J l / (3 I_0), b = 3 I_0 gamma / (rho J l), J = pi r^4 / 2. Inputs rho [kg/m^3],
    r [m], l [m] are Estimates or numbers; ParameterError if rho J l / 3 exceeds 10% of I_0.
    """
    gamma = _decay_rate_estimate(decay_rate)
    inertia = as_estimate(moment_of_inertia, "moment_of_inertia", "kg m^2")
    rho = as_estimate(density, "density", "kg/m^3")
    r = as_estimate(radius, "radius", "m")
    l = as_estimate(length, "length", "m")
    require_positive("decay_rate", gamma.value, "1/s")
    for name, estimate in (("moment_of_inertia", inertia), ("density", rho), ("radius", r), ("length", l)):
        require_positive(name, estimate.value, estimate.unit)
    polar_moment = math.pi * r.value ** 4 / 2.0
    rod_inertia = rho.value * polar_moment * l.value / 3.0
    if rod_inertia > MAX_ROD_INERTIA_FRACTION * inertia.value:
        raise ParameterError(
            f"moment_of_inertia must be >= {rod_inertia / MAX_ROD_INERTIA_FRACTION:.3g} kg m^2 (10 times the "
            f"rod's rho J l / 3) for the pendulum damping model, got {inertia.value:.3g} kg m^2")
    b = 3.0 * inertia.value * gamma.value / (rho.value * polar_moment * l.value)
    return propagate(b, [(b / gamma.value, gamma), (b / inertia.value, inertia), (-b / rho.value, rho),
                         (-4.0 * b / r.value, r), (-b / l.value, l)], "1/s", gamma.n)


def twist_damping_from_rod_mode(decay_rate) -> Estimate:
    """Twist damping b [1/s] from the decay rate gamma [1/s] (or DecayFit) of a twist mode of the rod itself:
    the paper's damped wave equation theta_tt + 2 b theta_t = c_theta^2 theta_ss gives every underdamped
    mode exp(-b t) cos(omega_d t), omega_d^2 = (k c_theta)^2 - b^2, so b = gamma."""
    gamma = _decay_rate_estimate(decay_rate)
    require_positive("decay_rate", gamma.value, "1/s")
    return Estimate(gamma.value, 0.0, gamma.n, "1/s", gamma.components)


def critical_damping_ratio(twist_damping, shear_modulus, density, length) -> Estimate:
    """b / (pi c_theta / L), c_theta = sqrt(mu / rho): 1 where the rod's fundamental twist mode is critically
    damped (> 1 overdamped); b [1/s], mu [Pa], rho [kg/m^3], L [m] as Estimates or numbers."""
    b = as_estimate(twist_damping, "twist_damping", "1/s")
    mu = _modulus_estimate(shear_modulus, "shear_modulus")
    rho = as_estimate(density, "density", "kg/m^3")
    l = as_estimate(length, "length", "m")
    require_nonnegative("twist_damping", b.value, "1/s")
    for name, estimate in (("shear_modulus", mu), ("density", rho), ("length", l)):
        require_positive(name, estimate.value, estimate.unit)
    critical = math.pi * math.sqrt(mu.value / rho.value) / l.value
    ratio = b.value / critical
    return propagate(ratio, [(1.0 / critical, b), (-0.5 * ratio / mu.value, mu),
                             (0.5 * ratio / rho.value, rho), (ratio / l.value, l)], "", b.n)


# --- assembling a Material ------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Calibration:
    """A Material assembled from calibrated constants, with the Estimates behind it (SI units).

    estimates: length, radius, density, youngs_modulus, shear_modulus, poisson_ratio (covariance-
    aware), twist_damping, twist_wave_speed [m/s] and critical_damping_ratio (when b > 0).
    """

    material: Material
    estimates: dict[str, Estimate]

    @property
    def uncertainties(self) -> dict[str, float]:
        """Standard error of each calibrated constant, by name [SI]."""
        return {name: est.stderr for name, est in self.estimates.items()}

    def table(self) -> pd.DataFrame:
        """One row per constant: value, stderr, relative_error, n, unit."""
        return pd.DataFrame({name: {"value": e.value, "stderr": e.stderr, "relative_error": e.relative_error,
                                    "n": e.n, "unit": e.unit} for name, e in self.estimates.items()}).T


def calibrate_material(length, radius, density, youngs_modulus, shear_modulus=None,
                       poisson_ratio=None, twist_damping=0.0, critical_stress: float | None = None,
                       min_fragment_length: float | None = None, name: str = "calibrated") -> Calibration:
    """A Material (and the Estimates behind it) from calibrated constants: length L [m], radius [m], density
    [kg/m^3], E [Pa] (or BucklingFit), and either mu [Pa] (or PendulumFit) or nu; twist_damping b [1/s];
    each an Estimate or a number; critical_stress [Pa] and min_fragment_length [m] passed through."""
    if (shear_modulus is None) == (poisson_ratio is None):
        raise ParameterError("calibrate_material needs exactly one of shear_modulus (Pa) and poisson_ratio")
    est = {"length": as_estimate(length, "length", "m"), "radius": as_estimate(radius, "radius", "m"),
           "density": as_estimate(density, "density", "kg/m^3"),
           "youngs_modulus": _modulus_estimate(youngs_modulus, "youngs_modulus")}
    e = est["youngs_modulus"]
    if shear_modulus is not None:
        est["shear_modulus"] = _modulus_estimate(shear_modulus, "shear_modulus")
        est["poisson_ratio"] = poisson_ratio_from_moduli(e, est["shear_modulus"])
    else:
        nu = as_estimate(poisson_ratio, "poisson_ratio")
        est["poisson_ratio"] = nu
        factor = 1.0 / (2.0 * (1.0 + nu.value))
        partials = [(factor, e), (-e.value * factor / (1.0 + nu.value), nu)]
        est["shear_modulus"] = propagate(e.value * factor, partials, "Pa", e.n)
    est["twist_damping"] = as_estimate(twist_damping, "twist_damping", "1/s")
    nu = est["poisson_ratio"].value
    if not (-1.0 < nu <= 0.5):
        raise ParameterError(f"poisson_ratio = E / (2 mu) - 1 must be in (-1, 0.5], got {nu:.4g} "
                             f"(E = {e.value:.4g} Pa, mu = {est['shear_modulus'].value:.4g} Pa): check E and mu")
    material = Material(est["length"].value, est["radius"].value, est["density"].value, e.value, nu,
                        twist_damping=est["twist_damping"].value, critical_stress=critical_stress,
                        min_fragment_length=min_fragment_length, name=name)
    mu, rho = est["shear_modulus"], est["density"]
    c = material.twist_wave_speed
    est["twist_wave_speed"] = propagate(c, [(0.5 * c / mu.value, mu), (-0.5 * c / rho.value, rho)], "m/s",
                                        min(mu.n, rho.n))
    if material.twist_damping > 0.0:
        est["critical_damping_ratio"] = critical_damping_ratio(est["twist_damping"], mu, rho, est["length"])
    return Calibration(material, est)


# --- bench files with units in the headers --------------------------------------------------

@lru_cache(maxsize=1)
def unit_registry():
    """The pint registry used at the file edges (the application registry)."""
    import pint
    return pint.get_application_registry()


HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?\s*$")


def parse_header(header: str) -> tuple[str, str | None]:
    """('length', 'cm') from 'length [cm]'; names lower-case with spaces as underscores, unit None if absent."""
    match = HEADER.match(str(header))
    if match is None or not match.group("name"):
        raise ParameterError(f"column header must read 'name [unit]' or 'name', got {header!r}")
    unit = match.group("unit")
    unit = unit.strip() if unit is not None and unit.strip() else None
    return re.sub(r"\s+", "_", match.group("name").strip().lower()), unit


def to_si(values, header: str, unit: str | None, target: str) -> np.ndarray:
    """Column values (n,) in unit converted to target ('m', 'kg', 'rad', 'rad/s', '' for counts) by pint;
    ParameterError naming the column and the expected dimension where the unit does not fit."""
    ureg = unit_registry()
    import pint
    values = np.asarray(values, dtype=float)
    expected = ureg.get_dimensionality(target) if target else "dimensionless"
    if unit is None:
        if target == "":
            return values
        raise ParameterError(f"column {header!r} needs its unit in brackets, e.g. '{parse_header(header)[0]} "
                             f"[{target}]' (units of {expected})")
    if target == "rad/s" and re.search(r"hz|hertz", unit, re.IGNORECASE):
        raise ParameterError(f"column {header!r} must have units of angular frequency (e.g. rad/s); for "
                             f"cycles per second name the column 'frequency [{unit}]'")
    check_expression(unit, f"column {header!r}", ureg)  # '9**9**9 m' would hang pint, '10**400' overflow
    try:
        return ureg.Quantity(values, unit).to(target or "dimensionless").magnitude
    except pint.errors.DimensionalityError as err:
        try:
            got = ureg.get_dimensionality(unit)
        except Exception:  # pint reads some units for conversion only ('m % m')
            got = err.dim1
        raise ParameterError(f"column {header!r} must have units of {expected} (e.g. {target or '1'}), "
                             f"got {unit!r} ({got})") from None
    except Exception:  # undefined or unreadable units; pint raises all kinds (KeyError for '(km)**(0)')
        raise ParameterError(f"column {header!r}: unknown unit {unit!r} (expected units of {expected})") from None


def read_bench_table(path, columns: Mapping[str, str], optional: Mapping[str, str] | None = None) -> pd.DataFrame:
    """A bench CSV ('#' comment lines allowed) as a DataFrame (n rows) of the named columns in SI: columns maps
    each required name to its SI unit ('m', 'kg', 's', 'rad', 'm/s', 'rad/s', '' for a pure number), optional
    likewise (missing ones left out); header units in brackets, e.g. 'length [cm]', parsed with pint."""
    try:
        raw = pd.read_csv(path, comment="#", skipinitialspace=True)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise ParameterError(f"path must be a readable CSV file, got {str(path)!r}: {err}") from None
    except UnicodeDecodeError as err:  # binary, or text in another encoding
        raise ParameterError(f"path must be a CSV file of UTF-8 text, got {str(path)!r} (byte {err.start} "
                             f"is not UTF-8)") from None
    except (ValueError, OverflowError) as err:
        raise ParameterError(f"path must be a readable CSV file, got {str(path)!r}: {err}") from None
    parsed: dict[str, tuple[str, str | None]] = {}
    for header in raw.columns:
        name, unit = parse_header(header)
        if name in parsed:
            raise ParameterError(f"column {name!r} appears twice in {str(path)!r}")
        parsed[name] = (header, unit)
    wanted = dict(columns)
    for name, target in (optional or {}).items():
        if name in parsed:
            wanted[name] = target
    table = {}
    for name, target in wanted.items():
        if name not in parsed:
            example = f"{name} [{target}]" if target else name
            raise ParameterError(f"bench file {str(path)!r} must have a column {example!r}; found "
                                 f"{list(raw.columns)}")
        header, unit = parsed[name]
        values = pd.to_numeric(raw[header], errors="coerce").to_numpy(dtype=float)
        if values.size == 0 or not np.all(np.isfinite(values)):
            raise ParameterError(f"column {header!r} must hold finite numbers in every row")
        table[name] = to_si(values, header, unit, target)
    frame = pd.DataFrame(table)
    frame.attrs["units"] = dict(wanted)
    return frame


def radius_from_csv(path) -> Estimate:
    """Radius [m] from a calipers CSV with a column 'diameter [mm]' (any length unit)."""
    return radius_from_diameters(read_bench_table(path, {"diameter": "m"})["diameter"])


def density_from_csv(path, radius, radius_stderr: float = 0.0) -> Estimate:
    """Density [kg/m^3] from a weighing CSV with columns 'mass [g]' and 'length [cm]' (any units)."""
    table = read_bench_table(path, {"mass": "kg", "length": "m"})
    return density_from_weighing(table["mass"], table["length"], radius, radius_stderr)


def buckling_from_csv(path, radius, radius_stderr: float = 0.0, end_conditions: str | float = "pinned-pinned",
                      gravity: float = STANDARD_GRAVITY) -> BucklingFit:
    """E from a buckling CSV with columns 'length [cm]' and 'mass [g]' (scale reading at buckling; any units)."""
    table = read_bench_table(path, {"length": "m", "mass": "kg"})
    return youngs_modulus_from_buckling(table["length"], table["mass"], radius, radius_stderr,
                                        end_conditions, gravity)


def pendulum_from_csv(path, moment_of_inertia, radius, inertia_stderr: float = 0.0,
                      radius_stderr: float = 0.0) -> PendulumFit:
    """mu from a pendulum CSV with 'length [cm]' and one of 'angular_frequency [rad/s]', 'frequency [Hz]'
    (omega = 2 pi f) or 'period [s]' (omega = 2 pi / T)."""
    table = read_bench_table(path, {"length": "m"},
                             optional={"angular_frequency": "rad/s", "frequency": "1/s", "period": "s"})
    given = [name for name in ("angular_frequency", "frequency", "period") if name in table]
    if len(given) != 1:
        raise ParameterError(f"pendulum file {str(path)!r} must have exactly one of the columns "
                             f"'angular_frequency [rad/s]', 'frequency [Hz]', 'period [s]', got {given}")
    values = table[given[0]].to_numpy()
    omega = {"angular_frequency": values, "frequency": 2.0 * math.pi * values,
             "period": 2.0 * math.pi / values}[given[0]]
    return shear_modulus_from_pendulum(table["length"], omega, moment_of_inertia, radius,
                                       inertia_stderr, radius_stderr)


def decay_from_csv(path) -> DecayFit:
    """DecayFit of a recorded pendulum trace with columns 'time [s]' and 'angle [deg]' (any units)."""
    table = read_bench_table(path, {"time": "s", "angle": "rad"})
    return fit_damped_oscillation(table["time"], table["angle"])


# --- measured fracture trials -> kappa_c -----------------------------------------------------

def read_trials(path) -> pd.DataFrame:
    """Measured trials from a CSV with 'twist [deg]', 'end_distance [cm]', 'fragments', optional 'speed [mm/s]'
    (any units) as a DataFrame (n rows) with SI columns twist_rad, end_distance_m, n_fragments, speed_m_s (NaN
    where not given)."""
    table = read_bench_table(path, {"twist": "rad", "end_distance": "m", "fragments": ""},
                             optional={"speed": "m/s"})
    fragments = table["fragments"].to_numpy()
    if np.any(fragments < 1) or np.any(fragments != np.round(fragments)):
        raise ParameterError("column 'fragments' must hold whole numbers >= 1")
    if np.any(table["end_distance"] <= 0.0):
        raise ParameterError("column 'end_distance' must hold distances > 0")
    speed = table["speed"].to_numpy() if "speed" in table else np.full(len(table), np.nan)
    return pd.DataFrame({"twist_rad": table["twist"].to_numpy(),
                         "end_distance_m": table["end_distance"].to_numpy(),
                         "n_fragments": fragments.astype(int), "speed_m_s": speed})


def critical_curvatures(material: Material, twists, end_distances,
                        n_elements: int | None = None) -> np.ndarray:
    """kappa_c [1/m] (n,) of the equilibria the trials reached at twists (n,) [rad] and end distances
    at fracture (n,) [m], following each trial's loading history (statics.loaded_equilibrium)."""
    twists = _finite_array("twists", twists, "rad")
    distances = _finite_array("end_distances", end_distances, "m")
    _same_size("end_distances", distances, twists.size)
    kappa = np.empty(twists.size)
    for i in range(twists.size):
        try:
            eq = loaded_equilibrium(material, float(distances[i]), float(twists[i]), n_elements=n_elements)
        except (ParameterError, StaticsError) as err:
            raise type(err)(f"trial at row index {i} (twist {math.degrees(twists[i]):.4g} deg, end_distance "
                            f"{distances[i]:.4g} m): {err}") from None
        kappa[i] = eq.kappa_max
    return kappa


def import_trials(path, material: Material, n_elements: int | None = None) -> pd.DataFrame:
    """Measured trials (read_trials) with kappa_c_per_m [1/m] from statics for the material: a DataFrame (n rows)
    with columns twist_rad, end_distance_m, n_fragments, speed_m_s, kappa_c_per_m, ready for a phase diagram."""
    trials = read_trials(path)
    trials["kappa_c_per_m"] = critical_curvatures(material, trials["twist_rad"], trials["end_distance_m"],
                                                  n_elements=n_elements)
    trials.attrs["material"] = material.summary()
    return trials[list(TRIAL_COLUMNS)]
