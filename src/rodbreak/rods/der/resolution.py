"""The mesh and time step a cascade needs: the smallest resolution whose outcome has converged.

With the "dynamic" fracture model (fracture.py, section 3) a crack responds to nothing faster
than its filter time tau_f = max(incubation time, opening time), and a bending wave of period
tau_f has the wavelength

    ell_f = 2 pi / k_f,   omega(k_f) = sqrt(EI / rho A) k_f^2 = 2 pi / tau_f,
    so ell_f = sqrt(2 pi tau_f sqrt(EI / rho A))     (5.9 mm for spaghetti, tau_f = 10 us).

The automatic mesh ("auto") resolves that wavelength with EDGES_PER_WAVELENGTH edges and the
minimum fragment length lambda with EDGES_PER_LAMBDA edges (the lambda rule then places a crack
within lambda / EDGES_PER_LAMBDA of where the continuous rule would), rounded up to an even
number of elements so that the rod has a vertex at L / 2. The rule was set from ladders of
`rodbreak converge` (README): at it, the fragment count equals that at twice the elements and
crack times agree within 5 %. The time step is DT_SAFETY times the Verlet stability limit
(never above the paper's 1 us). The paper model has no such cut-off (its outcomes keep changing
with the mesh); its "auto" is the paper's own 50 elements and 1 us.
"""

from __future__ import annotations

import math
from collections.abc import Callable
import warnings
from dataclasses import dataclass


from ...model.fracture import FractureModel, fracture_model
from ...errors import ParameterError
from ...model.material import Material

EDGES_PER_WAVELENGTH = 10
EDGES_PER_LAMBDA = 20
DT_SAFETY = 0.8
PAPER_ELEMENTS = 50
PAPER_TIME_STEP = 1e-6
MIN_ELEMENTS = 50
MAX_ELEMENTS = 20000


class ResolutionWarning(UserWarning):
    """A user-chosen mesh or time step is coarser than a converged outcome needs."""


def filter_wavelength(material: Material, model: FractureModel) -> float | None:
    """ell_f [m]: the shortest bending wavelength the fracture model responds to (None: no cut-off)."""
    tau = max(model.averaging_time(), model.opening_time(material))
    if model.name == "paper" or tau <= 0.0:
        return None
    return math.sqrt(2.0 * math.pi * tau * material.bending_constant)


def auto_elements(material: Material, min_fragment_length: float, model: FractureModel) -> int:
    """Smallest even N resolving ell_f with EDGES_PER_WAVELENGTH and lambda with EDGES_PER_LAMBDA edges."""
    wavelength = filter_wavelength(material, model)
    if wavelength is None:
        return PAPER_ELEMENTS
    need = max(MIN_ELEMENTS, material.length * EDGES_PER_WAVELENGTH / wavelength)
    if min_fragment_length > 0.0:
        need = max(need, material.length * EDGES_PER_LAMBDA / min_fragment_length)
    if not need < MAX_ELEMENTS:  # (a lambda of 1e-310 m: an infinite need) the finest mesh allowed
        return MAX_ELEMENTS
    n = int(math.ceil(need - 1e-9))
    return min(n + (n % 2), MAX_ELEMENTS)


def stability_limit(material: Material, n_elements: int) -> float:
    """Verlet stability limit [s] of a rod of N equal edges (Material.stable_time_step)."""
    return material.stable_time_step(material.length / n_elements)


def auto_time_step(material: Material, n_elements: int, model: FractureModel,
                   limit_of: Callable[[Material, int], float] = stability_limit) -> float:
    """DT_SAFETY times the stability limit (limit_of(material, N) [s]; default the Verlet limit of
    the discrete elastic rod), at most 1 us (the paper's 1 us for the paper model when stable)."""
    limit = limit_of(material, n_elements)
    return min(PAPER_TIME_STEP, DT_SAFETY * limit) if model.name != "paper" else (
        PAPER_TIME_STEP if PAPER_TIME_STEP <= limit else DT_SAFETY * limit)


@dataclass(frozen=True)
class Resolution:
    """The mesh and step of a run: n_elements, dt [s], the mesh a converged outcome needs
    (auto_n_elements) and lambda / h (edges_per_lambda)."""

    n_elements: int
    dt: float
    auto_n_elements: int
    edges_per_lambda: float

    def summary(self) -> dict:
        """JSON-ready fields."""
        return {"n_elements": self.n_elements, "dt_s": self.dt,
                "edges_per_lambda": self.edges_per_lambda,
                "converged_n_elements": self.auto_n_elements}


def parse_elements(n_elements) -> int | str:
    """'auto' (or None) or an integer >= 2."""
    if n_elements is None or (isinstance(n_elements, str) and n_elements.strip().lower() == "auto"):
        return "auto"
    if isinstance(n_elements, bool):
        raise ParameterError(f"n_elements must be 'auto' or an integer in [2, {MAX_ELEMENTS}], got {n_elements!r}")
    try:
        value = int(n_elements)
    except (TypeError, ValueError):
        raise ParameterError(f"n_elements must be 'auto' or an integer in [2, {MAX_ELEMENTS}], got {n_elements!r}") from None
    if value != n_elements and not (isinstance(n_elements, str) and n_elements.strip() == str(value)):
        raise ParameterError(f"n_elements must be 'auto' or an integer in [2, {MAX_ELEMENTS}], got {n_elements!r}")
    if not 2 <= value <= MAX_ELEMENTS:
        raise ParameterError(f"n_elements must be 'auto' or an integer in [2, {MAX_ELEMENTS}], got {n_elements!r}")
    return value


def resolve(material: Material, min_fragment_length: float, n_elements="auto", dt: float | None = None,
            model: "str | FractureModel | None" = None, warn: bool = True, stacklevel: int = 3,
            limit_of: Callable[[Material, int], float] = stability_limit) -> Resolution:
    """The resolution of a cascade run: n_elements ('auto' or N) and dt (None: auto) for lambda [m];
    limit_of(material, N) [s] is the rod model's stability limit (default the discrete elastic rod's).

    Warns (ResolutionWarning, one line, attributed stacklevel frames up: the caller's caller) when a
    chosen N is below the converged one for the dynamic model; ParameterError when a chosen dt is
    above the stability limit.
    """
    model = fracture_model(model)
    need = auto_elements(material, min_fragment_length, model)
    chosen = parse_elements(n_elements)
    n = need if chosen == "auto" else chosen
    limit = limit_of(material, n)
    if dt is None:
        step = auto_time_step(material, n, model, limit_of)
    else:
        step = float(dt)
        if not (math.isfinite(step) and step > 0.0):
            raise ParameterError(f"dt must be > 0 s, got {dt!r}")
        if step > limit:
            raise ParameterError(
                f"dt must be <= {limit:.3g} s, the stability limit at {n} elements; got dt = {step:.3g} s "
                "(leave dt unset to have it chosen)")
    per_lambda = min_fragment_length * n / material.length
    if warn and chosen != "auto" and model.name != "paper" and n < need:
        warnings.warn(f"n_elements={n} under-resolves the cascade: converged outcomes need >= {need} "
                      f"(lambda spans {per_lambda:.1f} elements); use n_elements='auto'",
                      ResolutionWarning, stacklevel=stacklevel)
    return Resolution(n, step, need, float(per_lambda))


__all__ = ["Resolution", "ResolutionWarning", "auto_elements", "auto_time_step", "filter_wavelength",
           "parse_elements", "resolve", "stability_limit"]

