"""Pendulum decay: damped-oscillation fit of a recorded trace, twist damping b, critical damping ratio."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit
from scipy.signal import find_peaks
from uncertainties import umath

from ...errors import ParameterError, require_nonnegative, require_positive
from .bench import modulus_estimate
from .checks import finite_array, same_size, sample_stderr
from .estimates import Estimate, as_estimate, fit_quantities

MAX_ROD_INERTIA_FRACTION = 0.1      # rod twist inertia rho J l / 3 allowed against I_0 (pendulum model)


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


def decay_guess(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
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
        w0 = umath.hypot(self.angular_frequency.quantity, self.decay_rate.quantity)
        return Estimate.of(w0, self.residuals.size, "rad/s")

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
    t = finite_array("times", times, "s")
    theta = finite_array("angles", angles, "rad")
    same_size("angles", theta, t.size)
    if t.size < 10 or np.any(np.diff(t) <= 0.0):
        raise ParameterError(f"times must be strictly increasing with at least 10 samples, got {t.size}")
    sigma = sample_stderr("angle_stderr", angle_stderr, t.size, "rad")
    tau = t - t[0]
    start = decay_guess(tau, theta)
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
    quantities = fit_quantities(popt, pcov, "decay fit ")
    units = ("rad", "1/s", "rad/s", "rad", "rad")
    estimates = [Estimate.of(q, t.size, u) for q, u in zip(quantities, units)]
    residuals = theta - damped_oscillation(tau, *popt)
    return DecayFit(*estimates, covariance=pcov, residuals=residuals, start_time=float(t[0]))


def decay_rate_estimate(decay) -> Estimate:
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
    gamma = decay_rate_estimate(decay_rate)
    inertia = as_estimate(moment_of_inertia, "moment_of_inertia", "kg m^2")
    rho = as_estimate(density, "density", "kg/m^3")
    r = as_estimate(radius, "radius", "m")
    l = as_estimate(length, "length", "m")
    require_positive("decay_rate", gamma.value, "1/s")
    for name, estimate in (("moment_of_inertia", inertia), ("density", rho), ("radius", r), ("length", l)):
        require_positive(name, estimate.value, estimate.unit)
    polar_moment = math.pi * r.quantity ** 4 / 2.0
    rod_inertia = rho.value * polar_moment.nominal_value * l.value / 3.0
    if rod_inertia > MAX_ROD_INERTIA_FRACTION * inertia.value:
        raise ParameterError(
            f"moment_of_inertia must be >= {rod_inertia / MAX_ROD_INERTIA_FRACTION:.3g} kg m^2 (10 times the "
            f"rod's rho J l / 3) for the pendulum damping model, got {inertia.value:.3g} kg m^2")
    b = 3.0 * inertia.quantity * gamma.quantity / (rho.quantity * polar_moment * l.quantity)
    return Estimate.of(b, gamma.n, "1/s")


def twist_damping_from_rod_mode(decay_rate) -> Estimate:
    """Twist damping b [1/s] from the decay rate gamma [1/s] (or DecayFit) of a twist mode of the rod itself:
    the paper's damped wave equation theta_tt + 2 b theta_t = c_theta^2 theta_ss gives every underdamped
    mode exp(-b t) cos(omega_d t), omega_d^2 = (k c_theta)^2 - b^2, so b = gamma."""
    gamma = decay_rate_estimate(decay_rate)
    require_positive("decay_rate", gamma.value, "1/s")
    return Estimate.of(gamma.quantity, gamma.n, "1/s")


def critical_damping_ratio(twist_damping, shear_modulus, density, length) -> Estimate:
    """b / (pi c_theta / L), c_theta = sqrt(mu / rho): 1 where the rod's fundamental twist mode is critically
    damped (> 1 overdamped); b [1/s], mu [Pa], rho [kg/m^3], L [m] as Estimates or numbers."""
    b = as_estimate(twist_damping, "twist_damping", "1/s")
    mu = modulus_estimate(shear_modulus, "shear_modulus")
    rho = as_estimate(density, "density", "kg/m^3")
    l = as_estimate(length, "length", "m")
    require_nonnegative("twist_damping", b.value, "1/s")
    for name, estimate in (("shear_modulus", mu), ("density", rho), ("length", l)):
        require_positive(name, estimate.value, estimate.unit)
    critical = math.pi * umath.sqrt(mu.quantity / rho.quantity) / l.quantity
    return Estimate.of(b.quantity / critical, b.n, "")
