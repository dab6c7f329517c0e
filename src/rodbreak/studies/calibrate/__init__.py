"""Material constants from raw bench measurements (paper Appendix), with first-order uncertainties.

Experiments: calipers (r), weighing (rho = m / (pi r^2 l)), Euler buckling on a scale (E), torsion
pendulum frequencies (mu), nu = E / (2 mu) - 1, pendulum decay (twist damping b); bench CSVs with
units in their headers ("length [cm]", parsed with pint), and measured fracture trials mapped to the
critical curvature kappa_c through statics.

Uncertainty model: each Estimate is a number with uncertainty of the `uncertainties` package,
linear in independent error sources; its stderr and its covariance with any other Estimate follow
from their derivatives by those sources. Estimates that share a source are correlated through it:
the caliper radius (source "radius") enters E ~ r^-4, mu ~ r^-4 and rho ~ r^-2, so in
nu = E / (2 mu) - 1 it cancels.

Modules: estimates (Estimate, error sources, covariance), bench (radius, density, E, mu, nu),
damping (decay fit, twist damping), calibration (the Material), tables (bench CSVs, measured
strengths to a Weibull fit with rodbreak.model.strength), trials.
"""

from .bench import (EFFECTIVE_LENGTH_FACTORS, STANDARD_GRAVITY, TAN_ROOT, BucklingFit, PendulumFit,
                    density_from_weighing, effective_length_factor, poisson_ratio_from_moduli,
                    radius_from_diameters, shear_modulus_from_pendulum, youngs_modulus_from_buckling)
from .calibration import Calibration, calibrate_material
from .damping import (MAX_ROD_INERTIA_FRACTION, DecayFit, critical_damping_ratio, damped_oscillation,
                      damped_oscillation_jacobian, fit_damped_oscillation, twist_damping_from_pendulum,
                      twist_damping_from_rod_mode)
from .estimates import (RADIUS_SOURCE, Estimate, as_estimate, correlation, covariance, measured,
                        named_source, new_source, propagate)
from .tables import (HEADER, buckling_from_csv, decay_from_csv, density_from_csv, parse_header,
                     pendulum_from_csv, radius_from_csv, read_bench_table, read_strengths,
                     strengths_from_csv, to_si)
from .trials import MAX_FRAGMENTS, TRIAL_COLUMNS, critical_curvatures, import_trials, read_trials

__all__ = [
    "EFFECTIVE_LENGTH_FACTORS", "HEADER", "MAX_ROD_INERTIA_FRACTION", "RADIUS_SOURCE", "STANDARD_GRAVITY",
    "MAX_FRAGMENTS", "TAN_ROOT", "TRIAL_COLUMNS",
    "BucklingFit", "Calibration", "DecayFit", "Estimate", "PendulumFit",
    "as_estimate", "buckling_from_csv", "calibrate_material", "correlation", "covariance",
    "critical_curvatures", "critical_damping_ratio", "damped_oscillation", "damped_oscillation_jacobian",
    "decay_from_csv", "density_from_csv", "density_from_weighing", "effective_length_factor",
    "fit_damped_oscillation", "import_trials", "measured", "named_source", "new_source", "parse_header",
    "pendulum_from_csv", "poisson_ratio_from_moduli", "propagate", "radius_from_csv", "radius_from_diameters",
    "read_bench_table", "read_strengths", "read_trials", "shear_modulus_from_pendulum", "strengths_from_csv",
    "to_si", "twist_damping_from_pendulum",
    "twist_damping_from_rod_mode", "youngs_modulus_from_buckling",
]
