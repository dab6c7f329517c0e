"""A Material assembled from calibrated constants, with the Estimates behind it."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd
from uncertainties import umath

from ...errors import ParameterError
from ...model.material import Material
from .bench import modulus_estimate, poisson_ratio_from_moduli
from .damping import critical_damping_ratio
from .estimates import Estimate, as_estimate, relative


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
           "youngs_modulus": modulus_estimate(youngs_modulus, "youngs_modulus")}
    e = est["youngs_modulus"]
    if shear_modulus is not None:
        est["shear_modulus"] = modulus_estimate(shear_modulus, "shear_modulus")
        est["poisson_ratio"] = poisson_ratio_from_moduli(e, est["shear_modulus"])
    else:
        nu = as_estimate(poisson_ratio, "poisson_ratio")
        est["poisson_ratio"] = nu
        est["shear_modulus"] = Estimate.of(e.quantity * (1.0 / (2.0 * (1.0 + nu.quantity))), e.n, "Pa")
    est["twist_damping"] = as_estimate(twist_damping, "twist_damping", "1/s")
    nu = est["poisson_ratio"].value
    if not (-1.0 < nu <= 0.5):
        raise ParameterError(f"poisson_ratio = E / (2 mu) - 1 must be in (-1, 0.5], got {nu:.4g} "
                             f"(E = {e.value:.4g} Pa, mu = {est['shear_modulus'].value:.4g} Pa): check E and mu")
    material = Material(est["length"].value, est["radius"].value, est["density"].value, e.value, nu,
                        twist_damping=est["twist_damping"].value, critical_stress=critical_stress,
                        min_fragment_length=min_fragment_length, name=name)
    mu, rho = est["shear_modulus"], est["density"]
    speed = material.twist_wave_speed * umath.sqrt(relative(mu.quantity) / relative(rho.quantity))
    est["twist_wave_speed"] = Estimate.of(speed, min(mu.n, rho.n), "m/s")
    if material.twist_damping > 0.0:
        est["critical_damping_ratio"] = critical_damping_ratio(est["twist_damping"], mu, rho, est["length"])
    return Calibration(material, est)
