"""The critical-curvature figure (paper Fig. 1f): first fractures in the plane of twist density and
critical curvature, with the critical curve of every stress criterion beside them: the ellipse of
Eq. 3 (paper criterion), the von Mises ellipse of Eq. 4 and the parabola of constant maximum
principal stress of Eq. 5."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ...model.fracture import CRITERIA, critical_curvature, criterion_name, stress_profile, yield_twist_density
from ...errors import ParameterError
from ...model.material import Material

from .drawing import new_figure

#: how each criterion's curve is drawn: (line style, colour, label), as in the paper's Fig. 1f
CRITERION_STYLES = {"paper": ("-", "black", "Eq. 3 (paper criterion)"),
                    "von_mises": ("--", "tab:blue", "Eq. 4 (von Mises)"),
                    "principal": ("-.", "tab:red", "Eq. 5 (max principal stress)")}


def critical_ellipse_curve(material: Material, sigma_c: float, criterion: str = "paper",
                           n_points: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A criterion's critical curve at sigma_c [Pa]: twist density (n,) [rad/m] from 0 to pure-torsion
    yield and kappa_c (n,) [1/m] there (fracture.critical_curvature)."""
    if int(n_points) != n_points or n_points < 2:
        raise ParameterError(f"n_points must be an integer >= 2, got {n_points!r}")
    top = yield_twist_density(sigma_c, material, criterion)
    density = np.linspace(0.0, top, int(n_points))
    kappa = np.array([critical_curvature(sigma_c, tw, material, criterion) for tw in density])
    return density, kappa


def criterion_stresses(twist_density: np.ndarray, curvature: np.ndarray, material: Material,
                       sigma_c: "float | Mapping[str, float] | None",
                       criteria: Sequence[str]) -> dict[str, float]:
    """sigma_c [Pa] of each criterion: one number for all, a mapping by name, or (None) fitted to
    the points (N,) [rad/m, 1/m] (analysis.fit_critical_stress; a single point: its own stress)."""
    if isinstance(sigma_c, Mapping):
        missing = [name for name in criteria if name not in sigma_c]
        if missing:
            raise ParameterError(f"sigma_c has no value for the criteria {missing}")
        return {name: float(sigma_c[name]) for name in criteria}
    if sigma_c is not None:
        return {name: float(sigma_c) for name in criteria}
    if twist_density.size == 0:
        raise ParameterError("sigma_c must be given when there are no points to fit it to")
    if twist_density.size == 1:
        return {name: float(stress_profile(curvature, twist_density, material, name)[0]) for name in criteria}
    from ...studies.analysis import fit_critical_stress

    twist = twist_density * material.length
    return {name: fit_critical_stress(twist, curvature, material, criterion=name).sigma_c for name in criteria}


def _points(name: str, values, size: int | None = None) -> np.ndarray:
    """Magnitudes (N,) of a 1-d array of points (NaN kept: a point not measured), a number standing
    for all size of them; ParameterError for infinities or a wrong length."""
    values = np.abs(np.asarray(values, dtype=float).ravel())
    if np.any(np.isinf(values)):
        raise ParameterError(f"{name} must be finite (NaN for a missing point)")
    if size is not None and values.size == 1:
        values = np.full(size, values[0])
    if size is not None and values.size != size:
        raise ParameterError(f"{name} must have one entry per point ({size}), got {values.size}")
    return values


def plot_critical_ellipse(twist_density, curvature, *, material: Material,
                          sigma_c: "float | Mapping[str, float] | None" = None,
                          criteria: Sequence[str] = tuple(CRITERIA), curvature_err=None,
                          twist_density_err=None, trials=None, data_label: str = "first fractures",
                          n_points: int = 200, figsize: tuple[float, float] = (5.5, 5.0),
                          dpi: float = 120) -> Figure:
    """First fractures at twist density theta' [rad/m] and curvature kappa_c [1/m] (N,) (magnitudes,
    with optional error bars of the same units) and the critical curve kappa_c(theta') of each
    criterion (paper Fig. 1f: Eq. 3 solid, Eq. 4 dashed, Eq. 5 dash-dotted) at its sigma_c [Pa]:
    one number, a mapping by criterion name, or None (fitted to the points per criterion, as the
    paper fits sigma_c and sigma_c^P separately). trials (theta', kappa) arrays add individual
    runs as grey dots; the top axis shows the twist Tw = theta' L [deg]. Points with a NaN
    coordinate (e.g. empty sectors) are left out, NaN errors drawn as none."""
    density = _points("twist_density", twist_density)
    kappa = _points("curvature", curvature, density.size)
    xerr = None if twist_density_err is None else _points("twist_density_err", twist_density_err, density.size)
    yerr = None if curvature_err is None else _points("curvature_err", curvature_err, density.size)
    keep = np.isfinite(density) & np.isfinite(kappa)
    density, kappa = density[keep], kappa[keep]
    xerr, yerr = (None if err is None else np.nan_to_num(err[keep], nan=0.0) for err in (xerr, yerr))
    criteria = [criterion_name(name) for name in criteria]
    stresses = criterion_stresses(density, kappa, material, sigma_c, criteria)

    fig = new_figure(figsize, dpi)
    ax = fig.add_subplot()
    top_density, top_kappa = 0.0, 0.0
    if trials is not None:
        trial_density, trial_kappa = (_points("trials", v) for v in trials)
        if trial_density.size != trial_kappa.size:
            raise ParameterError(f"trials must be two arrays of the same length, got {trial_density.size} "
                                 f"and {trial_kappa.size}")
        ax.plot(trial_density, trial_kappa, ".", color="0.65", markersize=4, label="trials", zorder=1)
        top_density = float(np.nanmax(trial_density, initial=0.0))
        top_kappa = float(np.nanmax(trial_kappa, initial=0.0))
    for name in criteria:
        style, colour, label = CRITERION_STYLES[name]
        line_density, line_kappa = critical_ellipse_curve(material, stresses[name], name, n_points)
        ax.plot(line_density, line_kappa, linestyle=style, color=colour, zorder=2,
                label=f"{label}: σ_c = {stresses[name] / 1e6:.3g} MPa")
        top_density, top_kappa = max(top_density, line_density[-1]), max(top_kappa, line_kappa[0])
    ax.errorbar(density, kappa, xerr=xerr, yerr=yerr, fmt="o", color="black", markersize=5,
                capsize=3, elinewidth=0.8, label=data_label, zorder=3)
    top_density = max(top_density, float(np.max(density + (0 if xerr is None else xerr), initial=0.0)))
    top_kappa = max(top_kappa, float(np.max(kappa + (0 if yerr is None else yerr), initial=0.0)))
    ax.set_xlim(-0.02 * top_density, 1.05 * top_density)
    ax.set_ylim(0.0, 1.08 * top_kappa)
    ax.set_xlabel("twist density θ' = Tw / L [rad/m]")
    ax.set_ylabel("critical curvature κ_c [1/m]")
    length = material.length
    twist_axis = ax.secondary_xaxis("top", functions=(lambda tw: np.degrees(tw * length),
                                                      lambda deg: np.radians(deg) / length))
    twist_axis.set_xlabel("twist Tw [deg]")
    fig.legend(loc="outside lower center", ncols=2, fontsize="x-small", frameon=False)
    return fig
