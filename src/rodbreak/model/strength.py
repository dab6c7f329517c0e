"""Weibull statistics of brittle strength: per-rod critical stresses and per-joint strengths with
the weakest-link size effect, and the maximum-likelihood fit of a table of measured strengths.

A segment of length l fails below the stress sigma with probability
    P(sigma; l) = 1 - exp(-(l / L0) (sigma / sigma0)^m),
modulus m, scale sigma0 at the reference length L0: its strength is Weibull with scale
sigma0 (l / L0)^(-1/m) (the size effect). A rod of joints i with segment lengths l_i (their
Voronoi cells) is as strong as its weakest joint, which is again Weibull with scale
sigma0 (sum l_i / L0)^(-1/m): per-joint strengths drawn this way give every mesh of one rod the
same strength statistics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, require_positive

#: Weibull moduli accepted, [MIN_MODULUS, MAX_MODULUS]. Measured brittle solids lie between about
#: 2 (chalk, porous ceramics) and 50 (fine glass fibres); below 1 a joint's failure rate would fall
#: as the stress rises and the spread of the strengths exceeds their mean (at m = 0.01 the rod's
#: weakest joint is 1e-30 of sigma_c, nothing a rod is made of), and above 200 the strengths differ
#: by under 1 % (coefficient of variation about 1.28 / m): a fixed strength in all but name
MIN_MODULUS = 1.0
MAX_MODULUS = 200.0

#: relative spreads accepted by --strength-disorder, [0, MAX_STRENGTH_DISORDER]: the normal spread
#: of the joint strengths is floored at sigma_c / 10 (strength_profile), and beyond 0.3 that floor
#: (3 standard deviations below the mean) holds more than 0.1 % of the joints, so on a fine mesh the
#: weakest joint is the floor itself, not the distribution asked for; a broad spread is a Weibull one
MAX_STRENGTH_DISORDER = 0.3


def check_modulus(modulus: float) -> float:
    """The Weibull modulus m, in [MIN_MODULUS, MAX_MODULUS]."""
    m = float(modulus)
    if not (math.isfinite(m) and MIN_MODULUS <= m <= MAX_MODULUS):
        raise ParameterError(f"weibull_modulus (--weibull-modulus) must be in [{MIN_MODULUS:g}, {MAX_MODULUS:g}] "
                             f"(brittle solids: about 2 to 50), got {modulus!r}")
    return m


def check_strength_disorder(disorder: float) -> float:
    """The relative spread of the joint strengths, in [0, MAX_STRENGTH_DISORDER]."""
    d = float(disorder)
    if not (math.isfinite(d) and 0.0 <= d <= MAX_STRENGTH_DISORDER):
        raise ParameterError(f"strength_disorder (--strength-disorder) must be in [0, {MAX_STRENGTH_DISORDER:g}] "
                             f"(a relative spread; its normal strengths are floored at sigma_c / 10, so a broader "
                             f"spread is --weibull-modulus), got {disorder!r}")
    return d


def size_effect_scale(scale: float, modulus: float, length, reference_length: float) -> np.ndarray:
    """Weibull scale sigma0 (l / L0)^(-1/m) [Pa] of segments of length l [m] (broadcast)."""
    length = np.asarray(length, dtype=float)
    return scale * (length / reference_length) ** (-1.0 / modulus)


def failure_probability(stress, scale: float, modulus: float, length: float,
                        reference_length: float) -> np.ndarray:
    """P(sigma; l) = 1 - exp(-(l / L0) (sigma / sigma0)^m) for stresses [Pa] (broadcast)."""
    stress = np.maximum(np.asarray(stress, dtype=float), 0.0)
    return -np.expm1(-(length / reference_length) * (stress / scale) ** modulus)


def weibull_strengths(segment_length, scale: float, modulus: float, reference_length: float,
                      rng: np.random.Generator) -> np.ndarray:
    """Strengths [Pa] of segments of lengths (K,) [m] drawn independently, each Weibull with
    scale size_effect_scale; a zero length (no segment) gets an infinite strength."""
    m = check_modulus(modulus)
    scale = require_positive("scale", scale, "Pa")
    length = np.asarray(segment_length, dtype=float)
    draw = rng.weibull(m, size=length.shape)
    with np.errstate(divide="ignore"):
        out = size_effect_scale(scale, m, length, reference_length) * draw
    return np.where(length > 0.0, out, np.inf)


def joint_segment_lengths(rest_lengths: np.ndarray, link_on: np.ndarray) -> np.ndarray:
    """Voronoi length of every vertex (M,) [m]: half the rest lengths of its material edges."""
    half = np.where(link_on, 0.5 * rest_lengths, 0.0)
    out = np.zeros(half.size + 1)
    out[:-1] += half
    out[1:] += half
    return out


@dataclass(frozen=True)
class WeibullFit:
    """A maximum-likelihood Weibull fit: modulus m and scale sigma0 [Pa] at reference_length [m]
    (uncertainties' correlated values: nominal_value, std_dev), the sample size and the log-likelihood."""

    modulus: object
    scale: object
    reference_length: float
    n: int
    log_likelihood: float

    def summary(self) -> dict:
        """Values and standard errors (JSON-able)."""
        return {"weibull_modulus": self.modulus.nominal_value, "weibull_modulus_stderr": self.modulus.std_dev,
                "weibull_scale_pa": self.scale.nominal_value, "weibull_scale_pa_stderr": self.scale.std_dev,
                "reference_length_m": self.reference_length, "n": self.n,
                "log_likelihood": self.log_likelihood}


def _negative_log_likelihood(params: np.ndarray, stress: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """-log L of (log m, log sigma0) for strengths [Pa] (n,) of segments l / L0 = ratio (n,) (vectorised over params columns)."""
    log_m, log_s = params[0], params[1]
    m = np.exp(log_m)[..., None]
    log_s = log_s[..., None]
    z = np.log(stress) - log_s          # log(sigma / sigma0)
    terms = np.log(ratio) + np.log(m) + (m - 1.0) * z - log_s - ratio * np.exp(m * z)
    return -np.sum(terms, axis=-1)


def fit_weibull(strengths, lengths=None, reference_length: float | None = None) -> WeibullFit:
    """Maximum-likelihood Weibull modulus and scale of measured strengths (n,) [Pa] of specimens of
    lengths (n,) [m] (default all the same, reference_length 1 m unless given; with several
    lengths the size effect is fitted too, reference_length defaulting to their median);
    standard errors and their correlation from the inverse observed information."""
    from scipy.differentiate import hessian  # (here: a cascade's strengths need neither, 0.3 s)
    from scipy.optimize import minimize
    from uncertainties import correlated_values, umath

    stress = np.asarray(strengths, dtype=float).ravel()
    if stress.size < 3 or not np.all(np.isfinite(stress) & (stress > 0)):
        raise ParameterError(f"strengths must be >= 3 finite values > 0 Pa, got {stress.size} values")
    if lengths is None:
        length = np.ones_like(stress) if reference_length is None else np.full(stress.size, float(reference_length))
    else:
        length = np.broadcast_to(np.asarray(lengths, dtype=float), stress.shape).copy()
        if not np.all(np.isfinite(length) & (length > 0)):
            raise ParameterError("lengths must be finite and > 0 m")
    ref = float(np.median(length)) if reference_length is None else require_positive(
        "reference_length", reference_length, "m")
    ratio = length / ref
    log_spread = np.std(np.log(stress))
    start = np.array([math.log(1.28 / max(log_spread, 1e-3)), float(np.mean(np.log(stress)))])
    fun = lambda p: float(_negative_log_likelihood(np.asarray(p)[:, None], stress, ratio)[0])  # noqa: E731
    best = minimize(fun, start, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000})
    best = minimize(fun, best.x, method="BFGS")
    info = hessian(lambda p: _negative_log_likelihood(p, stress, ratio), best.x).ddf
    try:
        covariance = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        raise ParameterError("strengths do not determine a Weibull fit (singular information)") from None
    log_m, log_s = correlated_values(best.x, covariance)
    return WeibullFit(umath.exp(log_m), umath.exp(log_s), ref, int(stress.size), -float(best.fun))


__all__ = ["WeibullFit", "check_modulus", "check_strength_disorder", "failure_probability", "fit_weibull",
           "joint_segment_lengths", "size_effect_scale", "weibull_strengths", "MAX_MODULUS", "MIN_MODULUS",
           "MAX_STRENGTH_DISORDER"]
