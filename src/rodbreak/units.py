"""Units at the edges: quantities like "24 cm", "270 deg", "3 mm/s", "19 MPa" parsed with pint to SI floats."""

from __future__ import annotations

import math
from functools import lru_cache

import pint

from .material import ParameterError

#: the SI unit each kind of setting is converted to, and an example for error messages
DIMENSIONS = {
    "length": ("m", "18 cm"),
    "angle": ("rad", "270 deg"),
    "speed": ("m/s", "3 mm/s"),
    "stress": ("Pa", "19 MPa"),
    "density": ("kg/m^3", "1.5 g/cm^3"),
    "time": ("s", "2 ms"),
    "rate": ("1/s", "1.68e4 1/s"),
    "mass": ("kg", "12 g"),
    "moment_of_inertia": ("kg*m^2", "2.1e-6 kg*m^2"),
    "frequency": ("rad/s", "62 rad/s"),
    "dimensionless": ("", "0.3"),
}


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The shared pint registry (degrees and radians as angles)."""
    return pint.UnitRegistry()


def _a(kind: str) -> str:
    """'a length', 'an angle': the kind with its article, for messages."""
    words = kind.replace("_", " ")
    return ("an " if words[0] in "aeiou" else "a ") + words


def parse_quantity(value, kind: str, name: str) -> float:
    """value (a number, taken as SI, or a string with units) as a float in the SI unit of kind."""
    unit, example = DIMENSIONS[kind]
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be {_a(kind)} such as '{example}', got {value!r}")
    if isinstance(value, (int, float)):
        number = float(value)
    else:
        text = str(value).strip()
        try:
            quantity = registry().Quantity(text)
        except Exception:
            raise ParameterError(f"{name} must be {_a(kind)} such as '{example}', "
                                 f"got {text!r} (not a number with units)") from None
        if not isinstance(quantity, pint.Quantity):
            number = float(quantity)
        elif quantity.unitless:
            number = float(quantity.magnitude)  # a plain number is SI
        else:
            try:
                number = float(quantity.to(unit or "").magnitude)
            except pint.DimensionalityError:
                raise ParameterError(f"{name} must be {_a(kind)} such as '{example}', "
                                     f"got {text!r} (units of {quantity.dimensionality})") from None
    if not math.isfinite(number):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return number


def parse_range(text: str, kind: str, name: str) -> list[float]:
    """'a:b:n' (n values from a to b) or 'a,b,c' (a list) as SI floats."""
    import numpy as np

    text = str(text).strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(f"{name} must be 'start:stop:count' or a comma list, got {text!r}")
        start, stop = (parse_quantity(p, kind, name) for p in parts[:2])
        try:
            count = int(parts[2])
        except ValueError:
            raise ParameterError(f"{name}: count must be an integer >= 1, got {parts[2]!r}") from None
        if count < 1:
            raise ParameterError(f"{name}: count must be an integer >= 1, got {count}")
        return [float(x) for x in np.linspace(start, stop, count)]
    return [parse_quantity(p, kind, name) for p in text.split(",") if p.strip()]
