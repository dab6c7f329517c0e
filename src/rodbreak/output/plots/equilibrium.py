"""The figure of an equilibrium: its shape, curvature and stress profile against arc length."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .drawing import (DrawnRod, RADIUS_SCALE, add_stress_colorbar, add_tube, bending_plane, criterion_label,
                      new_figure, stress_norm, tube_width)


def plot_equilibrium(eq, *, sigma_c: float | None = None, radius_scale: float = RADIUS_SCALE,
                     figsize: tuple[float, float] = (6.4, 7.0), dpi: float = 120) -> Figure:
    """An Equilibrium: its shape in the bending plane [cm] coloured by stress, curvature [1/m]
    (and twist density [rad/m]) and effective stress [MPa] against arc length [cm], sigma_c
    (argument, else the material's) and the peak marked; the stress axis names the criterion
    (the table model.criteria)."""
    material = eq.rod.material
    sigma_c = material.critical_stress if sigma_c is None else float(sigma_c)
    s_cm = np.asarray(eq.arc_length) * 100
    plane = bending_plane(eq.positions)
    xy = plane.project(eq.positions)
    peak = int(eq.peak_index)

    fig = new_figure(figsize, dpi)
    ax_shape, ax_kappa, ax_stress = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1.2, 1, 1]})
    ax_shape.set_aspect("equal")
    pad = 0.01
    ax_shape.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax_shape.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    norm = stress_norm(eq.stress, sigma_c)
    add_tube(ax_shape, DrawnRod([xy], [np.asarray(eq.stress)], np.zeros((0, 2))), norm,
                    linewidth=tube_width(ax_shape, material.radius, radius_scale))
    ax_shape.plot(*xy[peak], marker="*", color="black", markersize=10, linestyle="none",
                  label=f"peak σ = {eq.peak_stress / 1e6:.3g} MPa")
    ax_shape.xaxis.set_major_formatter(lambda v, _: f"{v * 100:g}")
    ax_shape.yaxis.set_major_formatter(lambda v, _: f"{v * 100:g}")
    ax_shape.set_xlabel("along the chord [cm]")
    ax_shape.set_ylabel("across [cm]")
    ax_shape.legend(fontsize="x-small", loc="lower center")
    ax_shape.set_title(f"equilibrium: D = {eq.end_distance * 100:.3g} cm, "
                       f"Tw = {np.degrees(eq.twist):.0f}°, diameter ×{radius_scale:g}", fontsize="small")
    add_stress_colorbar(fig, norm, eq.stress, sigma_c, cax=ax_shape.inset_axes([1.03, 0.0, 0.03, 1.0]),
                        label=criterion_label(eq.criterion, meaning=False))

    ax_kappa.plot(s_cm, eq.curvature, color="C0", marker=".", label="curvature κ")
    ax_kappa.set_ylabel("curvature κ [1/m]", color="C0")
    ax_kappa.set_ylim(bottom=0)
    if np.any(np.asarray(eq.twist_density) != 0):
        twin = ax_kappa.twinx()
        twin.plot(s_cm, eq.twist_density, color="C1", linestyle="--", label="twist density θ'")
        twin.set_ylabel("twist density θ' [rad/m]", color="C1")
        density = np.asarray(eq.twist_density)
        twin.set_ylim(min(0.0, 1.1 * density.min()), max(0.0, 1.1 * density.max()))
        twin.ticklabel_format(axis="y", useOffset=False)
    ax_kappa.set_xlabel("arc length s [cm]")

    ax_stress.plot(s_cm, np.asarray(eq.stress) / 1e6, color="C3", marker=".")
    ax_stress.plot(s_cm[peak], eq.stress[peak] / 1e6, marker="*", color="black", markersize=10)
    if sigma_c is not None:
        ax_stress.axhline(sigma_c / 1e6, color="black", linestyle=":", label=f"σ_c = {sigma_c / 1e6:.3g} MPa")
        ax_stress.legend(fontsize="x-small", loc="lower center")
    ax_stress.set_ylabel(criterion_label(eq.criterion))
    ax_stress.set_xlabel("arc length s [cm]")
    ax_stress.set_ylim(bottom=0)
    return fig

