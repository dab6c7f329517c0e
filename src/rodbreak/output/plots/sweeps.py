"""Figures of sweeps: the phase diagram of fragment numbers over twist and kappa_c with the
critical curve (paper Fig. 1e) and the quench scaling laws (Fig. 2d,e)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator

from ...errors import ParameterError

from .drawing import new_figure


def _xy_arrays(name: str, line) -> tuple[np.ndarray, np.ndarray]:
    """A (x, y) pair of equal-length 1-d arrays (ParameterError otherwise)."""
    try:
        x, y = (np.asarray(v, dtype=float).ravel() for v in line)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a pair of arrays (x, y), got {line!r}") from None
    if x.size != y.size or x.size < 2:
        raise ParameterError(f"{name} must be two arrays of the same length >= 2, got {x.size} and {y.size}")
    return x, y


def agreement_caption(theory_agreement: float) -> str:
    """Two lines saying what a theory agreement (a fraction in [0, 1]) of a phase diagram measures."""
    return (f"theory agreement {theory_agreement:.2f}: the share of points where\n"
            "Eq. 7 (κ_c below the binary line) predicts N = 2 exactly when N = 2")


def plot_phase_diagram(twist_deg, kappa_c, n_fragments, *, kappa_err=None,
                       critical_line=None, binary_line=None, theory_agreement: float | None = None,
                       figsize: tuple[float, float] = (6.0, 4.5), dpi: float = 120) -> Figure:
    """Mean fragment number (colour) over twist [deg] and kappa_c [1/m] (paper Fig. 1e):
    critical_line (twist_deg, kappa_c) e.g. Eq. 3, drawn solid; binary_line (twist_deg, kappa)
    e.g. Eq. 7, dashed, the binary region below it (and below critical_line) shaded. The legend
    sits under the axes, off the data; theory_agreement (fraction) is explained in the title."""
    twist_deg = np.asarray(twist_deg, dtype=float).ravel()
    kappa_c = np.asarray(kappa_c, dtype=float).ravel()
    n_fragments = np.asarray(n_fragments, dtype=float).ravel()
    if not (twist_deg.size == kappa_c.size == n_fragments.size) or twist_deg.size == 0:
        raise ParameterError("twist_deg, kappa_c and n_fragments must be non-empty and of the same length, got "
                             f"{twist_deg.size}, {kappa_c.size}, {n_fragments.size}")
    fig = new_figure(figsize, dpi)
    ax = fig.add_subplot()
    if binary_line is not None:
        bx, by = _xy_arrays("binary_line", binary_line)
        top = by
        if critical_line is not None:
            cx, cy = _xy_arrays("critical_line", critical_line)
            order = np.argsort(cx)
            ceiling = np.interp(bx, cx[order], cy[order], left=np.nan, right=np.nan)
            top = np.where(np.isfinite(ceiling), np.minimum(by, ceiling), by)
        ax.fill_between(bx, 0.0, top, color="tab:purple", alpha=0.25, linewidth=0,
                        label="binary fracture predicted")
        ax.plot(bx, by, color="tab:purple", linestyle="--", label="binary limit (Eq. 7)")
    if critical_line is not None:
        cx, cy = _xy_arrays("critical_line", critical_line)
        ax.plot(cx, cy, color="black", label="critical curve (Eq. 3)")
    if kappa_err is not None:
        ax.errorbar(twist_deg, kappa_c, yerr=np.asarray(kappa_err, dtype=float), fmt="none",
                    ecolor="grey", elinewidth=0.8, capsize=2, zorder=2)
    top_n = max(3.0, float(np.nanmax(n_fragments)))
    points = ax.scatter(twist_deg, kappa_c, c=n_fragments, cmap="viridis", vmin=2.0, vmax=top_n,
                        s=45, edgecolors="black", linewidths=0.5, zorder=3)
    fig.colorbar(points, ax=ax, label="mean fragment number N")
    ax.set_xlabel("twist Tw [deg]")
    ax.set_ylabel("critical curvature κ_c [1/m]")
    ax.set_ylim(bottom=0)
    if ax.get_legend_handles_labels()[0]:
        fig.legend(loc="outside lower center", ncols=2, fontsize="x-small", frameon=False)
    if theory_agreement is not None:
        ax.set_title(agreement_caption(float(theory_agreement)), fontsize="x-small")
    return fig


def power_law_exponent(x, y) -> float:
    """Log-log slope of a power law given as arrays x (n,), y (n,) (least squares)."""
    x, y = _xy_arrays("fit", (x, y))
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def plot_quench_scaling(speed, fragment_length, fragment_number, *, length_err=None,
                        number_err=None, length_fit=None, number_fit=None,
                        figsize: tuple[float, float] = (9.0, 4.0), dpi: float = 120) -> Figure:
    """Quench scaling (paper Fig. 2d,e) on log-log axes: lambda [m, shown in cm] and N against
    v [m/s, shown in mm/s] with error bars; fitted power laws as (v, lambda) and (v, N) arrays,
    labelled with their exponents."""
    speed = np.asarray(speed, dtype=float).ravel()
    if np.any(speed <= 0):
        raise ParameterError("speed must be > 0 m/s everywhere (log axes)")
    fig = new_figure(figsize, dpi)
    ax_length, ax_number = fig.subplots(1, 2)
    panels = ((ax_length, fragment_length, length_err, length_fit, 100.0,
               "min fragment length λ [cm]", "fragment_length", r"\lambda"),
              (ax_number, fragment_number, number_err, number_fit, 1.0, "fragment number N",
               "fragment_number", "N"))
    for ax, values, err, fit, scale, label, name, symbol in panels:
        values = np.asarray(values, dtype=float).ravel()
        if values.size != speed.size:
            raise ParameterError(f"{name} must have one entry per speed ({speed.size}), got {values.size}")
        yerr = None if err is None else np.asarray(err, dtype=float) * scale
        ax.errorbar(speed * 1e3, values * scale, yerr=yerr, fmt="o", color="C0", capsize=3,
                    label="data (± error)")
        if fit is not None:
            fx, fy = _xy_arrays(f"{name} fit", fit)
            exponent = power_law_exponent(fx, fy)
            ax.plot(fx * 1e3, fy * scale, color="C3",
                    label=rf"fit ${symbol} \propto v^{{{exponent:.2f}}}$")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 3.0, 5.0)))
        ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_xlabel("quench speed v [mm/s]")
        ax.set_ylabel(label)
        ax.legend(fontsize="small")
        ax.grid(True, which="both", alpha=0.3)
    ax_length.set_title("λ(v) = λ0 (v/v0)^(-1/4) is the model's input,\nnot a prediction",
                        fontsize="small")
    ax_number.set_title("N(v): the model's prediction", fontsize="small")
    return fig

