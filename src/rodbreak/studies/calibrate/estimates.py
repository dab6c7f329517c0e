"""Calibrated quantities with first-order uncertainties carried by the `uncertainties` package.

An Estimate wraps a number with uncertainty (uncertainties.UFloat) whose derivatives with respect
to independent error sources (uncertainties Variables) give its standard error and its
correlations with every other Estimate built from the same sources. A named source (such as
"radius") is one unit-variance Variable shared by every Estimate that names it, so a caliper
radius entering E ~ r^-4, mu ~ r^-4 and rho ~ r^-2 correlates them, and cancels in E / mu.
"""

from __future__ import annotations

import math
import uuid
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Sequence

import numpy as np
from uncertainties import UFloat, correlated_values, covariance_matrix, ufloat

from ...errors import ParameterError, require_nonnegative

RADIUS_SOURCE = "radius"            # error-source name of a caliper radius given as a float


def new_source(label: str) -> str:
    """A unique error-source name 'label:xxxxxxxx' (for errors not shared with other estimates)."""
    return f"{label}:{uuid.uuid4().hex[:8]}"


@lru_cache(maxsize=None)
def named_source(name: str) -> UFloat:
    """The unit-variance error source (value 0, stderr 1) of the given name, one per name."""
    return ufloat(0.0, 1.0, tag=name)


def exact(value: float) -> UFloat:
    """value as a number with uncertainty that depends on no error source."""
    return UFloat(float(value), {})


def independent(value: float, stderr: float, label: str) -> UFloat:
    """value with its own unshared error source of standard error stderr, tagged 'label:xxxxxxxx' (exact if 0)."""
    if stderr == 0.0:
        return exact(value)
    return ufloat(float(value), float(stderr), tag=new_source(label))


def relative(quantity: UFloat) -> UFloat:
    """quantity / its value: 1 with the quantity's relative error (scales a result by x / x_0)."""
    return quantity / quantity.nominal_value


@dataclass(frozen=True, eq=False)
class Estimate:
    """A calibrated quantity: value and standard error [unit], from n measurements.

    quantity: the value as an uncertainties number, whose derivatives by the independent error
    sources carry the correlations with other estimates (built from value and stderr as one
    unshared source where not given). residuals (n,) [data unit] and covariance (p, p) of the
    fit, where from a fit.
    """

    value: float
    stderr: float = 0.0
    n: int = 1
    unit: str = ""
    residuals: np.ndarray | None = field(default=None, repr=False)
    covariance: np.ndarray | None = field(default=None, repr=False)
    quantity: UFloat | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.quantity is not None:
            object.__setattr__(self, "value", self.quantity.nominal_value)
            object.__setattr__(self, "stderr", self.quantity.std_dev)
        value = float(self.value)
        if not math.isfinite(value):
            raise ParameterError(f"value must be finite, got {self.value!r}")
        stderr = require_nonnegative("stderr", self.stderr, self.unit)
        quantity = self.quantity
        if quantity is None:
            quantity = independent(value, stderr, "independent")
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "stderr", stderr)
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "quantity", quantity)

    @classmethod
    def of(cls, quantity: UFloat, n: int = 1, unit: str = "", residuals: np.ndarray | None = None,
           covariance: np.ndarray | None = None) -> Estimate:
        """The Estimate of an uncertainties number [unit] from n measurements."""
        return cls(quantity.nominal_value, quantity.std_dev, n, unit, residuals, covariance, quantity)

    @property
    def components(self) -> dict[str, float]:
        """Signed first-order contributions [unit] by error-source name (stderr is their root sum square)."""
        components: dict[str, float] = {}
        for source, derivative in self.quantity.derivatives.items():
            contribution = float(derivative) * source.std_dev
            if contribution != 0.0:
                components[source.tag] = components.get(source.tag, 0.0) + contribution
        return components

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
    """An input Estimate [unit] whose error belongs to the named source (shared by every estimate using it)."""
    stderr = require_nonnegative("stderr", stderr, unit)
    if source is None or stderr == 0.0:
        return Estimate(value, stderr, n, unit)
    return Estimate.of(float(value) + stderr * named_source(source), n, unit)


def as_estimate(quantity, name: str, unit: str = "") -> Estimate:
    """An Estimate as given, or an exact one (no error) for a plain number [unit]."""
    if isinstance(quantity, Estimate):
        return quantity
    try:
        value = float(quantity)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or an Estimate [{unit}], got {quantity!r}") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite [{unit}], got {quantity!r}")
    return Estimate(value, 0.0, 1, unit)


def with_error(quantity, stderr: float, name: str, unit: str, source: str | None) -> Estimate:
    """An Estimate as given, or a number [unit] with its stderr assigned to the named source (unshared if None)."""
    if isinstance(quantity, Estimate):
        if stderr:
            raise ParameterError(f"{name}_stderr must be 0 when {name} is an Estimate (it has its own error)")
        return quantity
    value = as_estimate(quantity, name, unit).value
    if source is not None:
        return measured(value, stderr, source, unit)
    stderr = require_nonnegative("stderr", stderr, unit)
    return Estimate.of(independent(value, stderr, name), 1, unit)


def propagate(value: float, partials: Sequence[tuple[float, Estimate]], unit: str = "",
              n: int = 1) -> Estimate:
    """First-order propagation: the Estimate of f = value with partial derivatives df/dx for each input x."""
    deviations = (float(derivative) * (estimate.quantity - estimate.value) for derivative, estimate in partials)
    return Estimate.of(float(value) + sum(deviations, exact(0.0)), n, unit)


def covariance(a: Estimate, b: Estimate) -> float:
    """First-order covariance of two estimates through their shared error sources [unit_a unit_b]."""
    return float(covariance_matrix([a.quantity, b.quantity])[0][1])


def correlation(a: Estimate, b: Estimate) -> float:
    """Correlation coefficient of two estimates (0 where either is exact)."""
    if a.stderr == 0.0 or b.stderr == 0.0:
        return 0.0
    return covariance(a, b) / (a.stderr * b.stderr)


def fit_quantities(values: np.ndarray, cov: np.ndarray, label: str) -> tuple[UFloat, ...]:
    """Fit parameters (p,) as uncertainties numbers reproducing the covariance (p, p), sources 'label<k>:...'."""
    cov = 0.5 * (cov + cov.T)
    tags = [new_source(f"{label}{k}") for k in range(cov.shape[0])]
    return tuple(correlated_values(np.asarray(values, dtype=float), cov, tags=tags))
