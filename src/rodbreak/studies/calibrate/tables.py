"""Bench CSV files with units in their headers ("length [cm]", parsed with pint) read into SI."""

from __future__ import annotations

import math
import re
import warnings
from typing import Mapping

import numpy as np
import pandas as pd
import pint

from ...errors import ParameterError
from ...model.units import check_expression, registry
from .bench import (STANDARD_GRAVITY, BucklingFit, PendulumFit, density_from_weighing, radius_from_diameters,
                    shear_modulus_from_pendulum, youngs_modulus_from_buckling)
from .damping import DecayFit, fit_damped_oscillation
from .estimates import Estimate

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
    ureg = registry()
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
    if not raw.index.equals(pd.RangeIndex(len(raw))):  # pandas made each row's surplus leading values an index
        raise ParameterError(f"path {str(path)!r}: its rows hold more values than its header has columns: a "
                             f"decimal comma ('1,43')? write a decimal point ('1.43')")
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
        if values.size == 0:
            raise ParameterError(f"path {str(path)!r}: column {header!r} must hold finite numbers, and it has no rows")
        if not np.all(np.isfinite(values)):
            row = int(np.flatnonzero(~np.isfinite(values))[0])
            text = str(raw[header].iloc[row])
            hint = (f": write a decimal point ({text.replace(',', '.')!r}), not a comma" if "," in text  # quoted '1,43'
                    else "")
            raise ParameterError(f"path {str(path)!r}: column {header!r} must hold finite numbers in every row, "
                                 f"got {text!r} in data row {row + 1}{hint}")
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


#: the fewest measured strengths a Weibull fit takes
MIN_STRENGTHS = 3


def read_strengths(path) -> pd.DataFrame:
    """Measured strengths of a CSV: column 'strength' [Pa] (n,) and, where the file has one,
    'length' [m] (n,); ParameterError naming the column unless there are MIN_STRENGTHS strengths
    > 0 that differ (equal ones leave the Weibull modulus unidentifiable) and lengths > 0."""
    table = read_bench_table(path, {"strength": "Pa"}, optional={"length": "m"})
    strength = table["strength"].to_numpy()
    if strength.size < MIN_STRENGTHS or np.any(strength <= 0.0):
        raise ParameterError(f"column 'strength' of {str(path)!r} must hold at least {MIN_STRENGTHS} strengths "
                             f"> 0, got {strength.size} rows" + (" with one <= 0" if np.any(strength <= 0.0) else ""))
    if np.ptp(strength) == 0.0:
        raise ParameterError(f"column 'strength' of {str(path)!r} holds {strength.size} equal strengths "
                             f"({strength[0]:.6g} Pa): with no spread the Weibull modulus is not identifiable "
                             "(it would be infinite); a fixed strength is a critical stress")
    if "length" in table and np.any(table["length"].to_numpy() <= 0.0):
        raise ParameterError(f"column 'length' of {str(path)!r} must hold specimen lengths > 0")
    return table


def strengths_from_csv(path, reference_length: float | None = None):
    """Weibull modulus and scale (strength.WeibullFit) of measured strengths (read_strengths): a CSV
    with a column 'strength [MPa]' (any stress unit) and optionally 'length [cm]' (specimen
    lengths: the size effect is fitted; the scale is that of reference_length [m], default the
    median length). Without lengths the scale is the specimens' own: reference_length must be
    None and the fit's reference_length is NaN (unknown). ParameterError where the strengths
    spread too little for a modulus up to strength.MAX_MODULUS."""
    from dataclasses import replace

    from ...model.strength import MAX_MODULUS, fit_weibull

    table = read_strengths(path)
    if "length" not in table and reference_length is not None:
        raise ParameterError(f"reference_length needs the specimens' lengths: {str(path)!r} has no column "
                             "'length [cm]', so its Weibull scale is that of the specimens' own length")
    with np.errstate(all="ignore"), warnings.catch_warnings():  # a near-degenerate fit is refused below
        warnings.simplefilter("ignore", RuntimeWarning)
        if "length" not in table:
            fit = replace(fit_weibull(table["strength"]), reference_length=math.nan)
        else:
            fit = fit_weibull(table["strength"], table["length"], reference_length)
    if not fit.modulus.nominal_value <= MAX_MODULUS:
        spread = np.ptp(table["strength"]) / np.median(table["strength"])
        raise ParameterError(f"column 'strength' of {str(path)!r} spreads by {100 * spread:.3g} % only: a Weibull "
                             f"modulus above {MAX_MODULUS:g} ({fit.modulus.nominal_value:.3g}) is a fixed strength, "
                             "a critical stress")
    return fit
