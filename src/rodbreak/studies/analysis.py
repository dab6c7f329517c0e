"""Results to figure-ready data: phase diagrams (Fig. 1e), sector averages and sigma_c fits
(Fig. 1f), power-law fits for quenching (Fig. 2d,e) and fragment-number distributions; SI units.

Tables are pandas DataFrames with one row per trial, as CascadeResult.summary() gives them
(columns "twist_rad", "kappa_c_per_m", "n_fragments", "fragment_lengths_m", "C"), plus
whatever parameter columns a sweep adds (e.g. "speed_m_s"). Column names are arguments.

Sector rays of Fig. 1f. The caption prints the rays as (mu^2 J L^-1 cos(n pi/2),
E^2 I sin(n pi/2)) for n = 0, 1, ..., 11, which gives only four directions. rodbreak reads the
angle as n pi / 22, so that n = 0..11 are 12 rays spanning the quarter plane in equal steps of
pi / 22; they bound 11 sectors, whereas the caption speaks of 10 sectors (perhaps one sector
held no data). The rays are drawn in the stress plane (twist stress mu r Tw / (sqrt(2) L),
bending stress E r kappa_c / 2), in which the critical ellipse of Eq. 3 is the circle of
radius sigma_c; the ray angles are an argument (SECTOR_RAYS is the default).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy.optimize import curve_fit

from ..model.fracture import stress_profile
from ..errors import ParameterError
from ..model.material import Material
from ..model.theory import PAPER_C, binary_curvature_limit, critical_curve, yield_twist

#: Default sector rays of Fig. 1f [rad]: n pi / 22 for n = 0..11 (12 rays, 11 sectors).
SECTOR_RAYS = np.linspace(0.0, math.pi / 2.0, 12)


class Estimate(NamedTuple):
    """A mean with its standard error and the number of values used."""

    value: float
    stderr: float
    count: int


class CriticalStressFit(NamedTuple):
    """sigma_c [Pa] fitted to (Tw, kappa_c) data, its standard error [Pa], reduced chi^2 (None without errors)."""

    sigma_c: float
    stderr: float
    reduced_chi2: float | None
    n_points: int
    criterion: str


class PowerLawFit(NamedTuple):
    """y = prefactor (x / reference_x)^exponent: estimates, standard errors, reduced chi^2 (None without errors)."""

    exponent: float
    exponent_stderr: float
    prefactor: float
    prefactor_stderr: float
    reduced_chi2: float | None
    n_points: int
    reference_x: float


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------


def _require_columns(table: pd.DataFrame, *columns: str) -> None:
    """ParameterError naming the first column missing from table."""
    for column in columns:
        if column not in table.columns:
            raise ParameterError(f"table must have a column {column!r}; it has {list(table.columns)}")


def _numeric(table: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """The given columns as floats (None -> NaN), rows with any NaN dropped."""
    _require_columns(table, *columns)
    numbers = table[list(columns)].apply(pd.to_numeric, errors="coerce").astype(float)
    return numbers.dropna()


def _group_mean(table: pd.DataFrame, by: str, value: str, name: str) -> pd.DataFrame:
    """Per value of `by`: mean_<name>, sem_<name> (NaN for one value) and count, sorted by `by`."""
    grouped = table.groupby(by, sort=True)[value]
    out = grouped.agg(["mean", "sem", "count"]).reset_index()
    return out.rename(columns={"mean": f"mean_{name}", "sem": f"sem_{name}"})


def power_law(x, prefactor: float, exponent: float, reference_x: float = 1.0) -> np.ndarray:
    """y = prefactor (x / reference_x)^exponent (shape of x)."""
    return prefactor * (np.asarray(x, dtype=float) / reference_x) ** exponent


# ---------------------------------------------------------------------------------------
# phase diagram (Fig. 1e) and the binary line (Eq. 7)
# ---------------------------------------------------------------------------------------


def phase_diagram(table: pd.DataFrame, twist: str = "twist_rad", kappa: str = "kappa_c_per_m",
                  fragments: str = "n_fragments", twist_bins: int | Sequence[float] = 8,
                  kappa_bins: int | Sequence[float] = 8) -> pd.DataFrame:
    """Per non-empty (Tw [rad], kappa_c [1/m]) bin: edges, centres, mean_fragments, sem_fragments,
    count and binary_fraction (share of trials with exactly 2 pieces). Bins: a count (equal
    widths over the data range as pandas.cut makes them) or edges (right-closed, the
    first bin also closed on the left); rows outside the edges are left out."""
    data = _numeric(table, [twist, kappa, fragments])
    if data.empty:
        raise ParameterError(f"table must have at least one row with finite {twist!r}, {kappa!r}, {fragments!r}")
    twist_code, twist_edges = pd.cut(data[twist], twist_bins, labels=False, retbins=True, include_lowest=True)
    kappa_code, kappa_edges = pd.cut(data[kappa], kappa_bins, labels=False, retbins=True, include_lowest=True)
    data = data.assign(twist_bin=twist_code, kappa_bin=kappa_code,
                       binary=(data[fragments] == 2).astype(float)).dropna(subset=["twist_bin", "kappa_bin"])
    grouped = data.groupby(["twist_bin", "kappa_bin"], sort=True)
    out = grouped.agg(mean_fragments=(fragments, "mean"), sem_fragments=(fragments, "sem"),
                      count=(fragments, "size"), binary_fraction=("binary", "mean")).reset_index()
    for prefix, codes, edges in (("twist", out["twist_bin"], twist_edges), ("kappa", out["kappa_bin"], kappa_edges)):
        index = codes.to_numpy(dtype=int)
        out[f"{prefix}_lo"] = edges[index]
        out[f"{prefix}_hi"] = edges[index + 1]
        out[f"{prefix}_mid"] = 0.5 * (edges[index] + edges[index + 1])
    columns = ["twist_lo", "twist_hi", "twist_mid", "kappa_lo", "kappa_hi", "kappa_mid",
               "mean_fragments", "sem_fragments", "count", "binary_fraction"]
    return out[columns]


def binary_line(material: Material, C: float = PAPER_C, twist: Sequence[float] | None = None,
                sigma_c: float | None = None, n_points: int = 101) -> pd.DataFrame:
    """Theory for Fig. 1e: columns twist_rad, binary_limit_per_m (Eq. 7) and critical_curvature_per_m
    (Eq. 3, NaN beyond yield) on twist [rad] (default: n_points from 0 to the yield twist)."""
    if twist is None:
        if int(n_points) < 2:
            raise ParameterError(f"n_points must be >= 2, got {n_points!r}")
        twist = np.linspace(0.0, yield_twist(material, sigma_c), int(n_points))
    twist = np.asarray(twist, dtype=float)
    return pd.DataFrame({"twist_rad": twist,
                         "binary_limit_per_m": binary_curvature_limit(twist, material, C),
                         "critical_curvature_per_m": critical_curve(twist, material, sigma_c)})


def estimate_C(table: pd.DataFrame, column: str = "C") -> Estimate:
    """Mean and standard error of C = max post-fracture curvature / kappa_c over the rows with a value."""
    values = _numeric(table, [column])[column]
    if values.empty:
        raise ParameterError(f"column {column!r} must hold at least one finite value")
    stderr = float(values.sem()) if values.size > 1 else math.nan
    return Estimate(float(values.mean()), stderr, int(values.size))


# ---------------------------------------------------------------------------------------
# stress plane, sector averages and sigma_c fits (Fig. 1f)
# ---------------------------------------------------------------------------------------


def stress_plane(twist, kappa, material: Material) -> tuple[np.ndarray, np.ndarray]:
    """(twist stress mu r Tw / (sqrt(2) L), bending stress E r kappa / 2) [Pa] for Tw [rad], kappa [1/m] (broadcast)."""
    twist = np.asarray(twist, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    twist_stress = material.shear_modulus * material.radius * twist / (math.sqrt(2.0) * material.length)
    bending_stress = material.youngs_modulus * material.radius * kappa / 2.0
    return np.broadcast_arrays(twist_stress, bending_stress)


def sector_averages(twist, kappa, material: Material, ray_angles: Sequence[float] = SECTOR_RAYS) -> pd.DataFrame:
    """Per sector between consecutive rays [rad] of the stress plane (|Tw|, |kappa| in the quarter plane):
    angle_lo, angle_hi, count, mean and standard deviation (ddof 1) of twist_stress, bending_stress,
    stress (distance from the origin, the Eq. 2 stress) [Pa], twist [rad] and kappa [1/m]; empty sectors give NaN."""
    rays = np.asarray(ray_angles, dtype=float)
    if rays.ndim != 1 or rays.size < 2 or np.any(np.diff(rays) <= 0) or rays[0] < 0 or rays[-1] > math.pi / 2:
        raise ParameterError(f"ray_angles must be >= 2 increasing angles in [0, pi/2] rad, got {ray_angles!r}")
    twist = np.abs(np.asarray(twist, dtype=float)).ravel()
    kappa = np.abs(np.asarray(kappa, dtype=float)).ravel()
    if twist.shape != kappa.shape:
        raise ParameterError(f"twist and kappa must have the same length, got {twist.size} and {kappa.size}")
    x, y = stress_plane(twist, kappa, material)
    points = pd.DataFrame({"twist_stress": x, "bending_stress": y, "stress": np.hypot(x, y),
                           "twist": twist, "kappa": kappa})
    points["sector"] = pd.cut(np.arctan2(y, x), rays, include_lowest=True)
    grouped = points.groupby("sector", observed=False)
    names = ["twist_stress", "bending_stress", "stress", "twist", "kappa"]
    means = grouped[names].mean().add_suffix("_mean")
    stds = grouped[names].std(ddof=1).add_suffix("_std")
    out = pd.concat([grouped.size().rename("count"), means, stds], axis=1).reset_index(drop=True)
    out.insert(0, "angle_hi", rays[1:])
    out.insert(0, "angle_lo", rays[:-1])
    order = ["angle_lo", "angle_hi", "count"] + [f"{n}_{s}" for n in names for s in ("mean", "std")]
    return out[order]


def fit_critical_stress(twist, kappa, material: Material, criterion: str = "paper", kappa_err=None) -> CriticalStressFit:
    """Least-squares fit (scipy curve_fit) of sigma_c [Pa] in kappa_c = critical_curve(Tw; sigma_c) to data
    Tw [rad], kappa_c [1/m] (N,); kappa_err [1/m] (N,) makes it a weighted fit with absolute errors."""
    twist = np.asarray(twist, dtype=float).ravel()
    kappa = np.abs(np.asarray(kappa, dtype=float)).ravel()
    if twist.shape != kappa.shape or twist.size < 2:
        raise ParameterError(f"twist and kappa must have the same length >= 2, got {twist.size} and {kappa.size}")
    if not (np.all(np.isfinite(twist)) and np.all(np.isfinite(kappa))):
        raise ParameterError("twist and kappa must be finite (rad, 1/m)")
    err = None
    if kappa_err is not None:
        err = np.broadcast_to(np.asarray(kappa_err, dtype=float), kappa.shape)
        if not np.all(np.isfinite(err) & (err > 0)):
            raise ParameterError("kappa_err must be finite and > 0 (1/m)")

    def model(tw: np.ndarray, sigma_c: float) -> np.ndarray:
        # beyond yield no curvature is critical: continue the curve by 0 so the fit stays smooth
        return np.nan_to_num(critical_curve(tw, material, sigma_c, criterion), nan=0.0)

    guess = float(np.median(stress_profile(kappa, twist / material.length, material, criterion)))
    popt, pcov = curve_fit(model, twist, kappa, p0=[guess], sigma=err, absolute_sigma=err is not None,
                           bounds=(0.0, np.inf), x_scale=[guess])
    sigma_c = float(popt[0])
    chi2 = None
    if err is not None:
        chi2 = float(np.sum(((kappa - model(twist, sigma_c)) / err) ** 2) / max(twist.size - 1, 1))
    return CriticalStressFit(sigma_c, float(np.sqrt(pcov[0, 0])), chi2, int(twist.size), criterion)


# ---------------------------------------------------------------------------------------
# power laws and quench scalings (Fig. 2d,e)
# ---------------------------------------------------------------------------------------


def fit_power_law(x, y, y_err=None, reference_x: float = 1.0) -> PowerLawFit:
    """Fit y = a (x / reference_x)^p by least squares on log y against log x (N,); with y_err (N,)
    the log errors y_err / y weight the fit and count as absolute. Standard error of a by the delta method."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ParameterError(f"x and y must have the same length, got {x.size} and {y.size}")
    if not (np.all(np.isfinite(x) & (x > 0)) and np.all(np.isfinite(y) & (y > 0))):
        raise ParameterError("x and y must be finite and > 0 for a log-log fit")
    if not (math.isfinite(reference_x) and reference_x > 0):
        raise ParameterError(f"reference_x must be > 0, got {reference_x!r}")
    log_err = None
    if y_err is not None:
        log_err = np.broadcast_to(np.asarray(y_err, dtype=float), y.shape) / y
        if not np.all(np.isfinite(log_err) & (log_err > 0)):
            raise ParameterError("y_err must be finite and > 0 (NaN standard errors come from single trials)")
    needed = 2 if log_err is not None else 3
    if x.size < needed:
        raise ParameterError(f"x must have at least {needed} points for this fit, got {x.size}")
    log_x = np.log(x / reference_x)
    log_y = np.log(y)

    def line(lx: np.ndarray, log_a: float, p: float) -> np.ndarray:
        return log_a + p * lx

    slope0 = np.polyfit(log_x, log_y, 1)[0] if np.ptp(log_x) > 0 else 0.0
    popt, pcov = curve_fit(line, log_x, log_y, p0=[np.mean(log_y), slope0], sigma=log_err,
                           absolute_sigma=log_err is not None)
    log_a, p = (float(v) for v in popt)
    se_log_a, se_p = (float(v) for v in np.sqrt(np.diag(pcov)))
    chi2 = None
    if log_err is not None:
        dof = x.size - 2
        chi2 = float(np.sum(((log_y - line(log_x, log_a, p)) / log_err) ** 2) / dof) if dof > 0 else math.nan
    prefactor = math.exp(log_a)
    return PowerLawFit(p, se_p, prefactor, prefactor * se_log_a, chi2, int(x.size), float(reference_x))


def smallest_fragment_by_speed(table: pd.DataFrame, speed: str = "speed_m_s",
                               lengths: str = "fragment_lengths_m") -> pd.DataFrame:
    """lambda(v) data (Fig. 2d): per speed [m/s], mean_smallest_length_m, sem_smallest_length_m and count of
    the shortest fragment of each trial [m]; trials with fewer than two fragments (no fracture) are left out."""
    _require_columns(table, speed, lengths)
    pieces = table[lengths].map(lambda value: np.asarray(value, dtype=float).ravel())
    broken = pieces.map(len) >= 2
    trials = pd.DataFrame({speed: pd.to_numeric(table.loc[broken, speed], errors="coerce"),
                           "smallest_length_m": pieces[broken].map(np.min)}).dropna()
    return _group_mean(trials, speed, "smallest_length_m", "smallest_length_m")


def fragment_number_by_speed(table: pd.DataFrame, speed: str = "speed_m_s",
                             fragments: str = "n_fragments") -> pd.DataFrame:
    """N(v) data (Fig. 2e): per speed [m/s], mean_fragments, sem_fragments and count."""
    data = _numeric(table, [speed, fragments])
    return _group_mean(data, speed, fragments, "fragments")


def fragment_distribution(table: pd.DataFrame, by: str | Sequence[str] = "twist_rad",
                          fragments: str = "n_fragments") -> pd.DataFrame:
    """Fragment-number distribution per parameter point: columns by..., n_fragments, count and
    probability (summing to 1 within each group), sorted by group and fragment number."""
    by = [by] if isinstance(by, str) else list(by)
    _require_columns(table, *by, fragments)
    data = table[by + [fragments]].dropna()
    counts = data.groupby(by, sort=True)[fragments].value_counts().reset_index(name="count")
    counts = counts.rename(columns={fragments: "n_fragments"}).sort_values(by + ["n_fragments"])
    counts["probability"] = counts["count"] / counts.groupby(by)["count"].transform("sum")
    return counts.reset_index(drop=True)
