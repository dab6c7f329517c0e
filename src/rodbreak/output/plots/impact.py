"""The figure of an impact sweep: fragment lengths and half the measured buckling wavelength
against the impact speed, with the fitted power laws and Gladden et al.'s V^(-1/2)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .drawing import new_figure


def plot_impact_scaling(table, fit=None, wavelength_fit=None, *,
                        figsize: tuple[float, float] = (6.0, 4.5), dpi: float = 120) -> Figure:
    """Mean fragment length [cm] of each run (dots) and per speed (squares) against the impact
    speed V [m/s], log-log, with the buckling wavelength of theory / 2 (dashed), half the
    measured one (triangles, where the table has it), the fits a V^p of both
    (analysis.PowerLawFit, if given) and a V^(-1/2) line through the middle speed (dotted)."""
    fig = new_figure(figsize, dpi)
    ax = fig.subplots()
    broken = table[table["n_fragments"] >= 2]
    ax.plot(broken["speed_m_s"], broken["mean_fragment_length_m"] * 100, linestyle="none",
            marker=".", color="C0", alpha=0.5, label="runs")
    means = broken.groupby("speed_m_s")["mean_fragment_length_m"].mean()
    ax.plot(means.index, means.to_numpy() * 100, linestyle="none", marker="s", color="C0",
            label="mean per speed")
    speeds = np.geomspace(table["speed_m_s"].min(), table["speed_m_s"].max(), 50)
    if "buckling_wavelength_m" in table:
        theory = table.groupby("speed_m_s")["buckling_wavelength_m"].first()
        ax.plot(theory.index, theory.to_numpy() * 50, linestyle="--", color="grey",
                label="half the fastest buckling wavelength")
    if "measured_buckling_wavelength_m" in table:
        measured = broken.dropna(subset=["measured_buckling_wavelength_m"])
        ax.plot(measured["speed_m_s"], measured["measured_buckling_wavelength_m"] * 50,
                linestyle="none", marker="^", color="C1", alpha=0.7,
                label="half the measured buckling wavelength")
    if wavelength_fit is not None:
        ax.plot(speeds, wavelength_fit.prefactor * (speeds / wavelength_fit.reference_x)
                ** wavelength_fit.exponent * 50, color="C1",
                label=f"wavelength fit: V^({wavelength_fit.exponent:.2f} ± {wavelength_fit.exponent_stderr:.2f})")
    if fit is not None:
        ax.plot(speeds, fit.prefactor * (speeds / fit.reference_x) ** fit.exponent * 100, color="C3",
                label=f"fit: V^({fit.exponent:.2f} ± {fit.exponent_stderr:.2f})")
    if len(means):
        middle = float(np.exp(np.mean(np.log(means.index.to_numpy()))))
        level = float(np.exp(np.mean(np.log(means.to_numpy()))))
        ax.plot(speeds, level * (speeds / middle) ** -0.5 * 100, color="black", linestyle=":",
                label="V^(-1/2) (Gladden et al. 2005)")
    min_length = table["min_fragment_length_m"].min()
    ax.axhline(min_length * 100, color="C2", linewidth=1, label="minimum fragment length λ")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("impact speed V [m/s]")
    ax.set_ylabel("fragment length [cm]")
    ax.legend(fontsize="x-small")
    return fig


__all__ = ["plot_impact_scaling"]
