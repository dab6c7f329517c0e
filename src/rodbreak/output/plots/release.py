"""The figure of a sudden release: the curvature against the similarity variable, and its
largest value against time with the window where the similarity solution holds."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ...model.theory import RELEASE_PEAK_ETA, RELEASE_PEAK_RATIO, release_curvature_ratio
from .drawing import new_figure

#: profiles drawn in the similarity panel, evenly spaced in the window
PROFILE_COUNT = 4


def plot_release(result, *, figsize: tuple[float, float] = (6.4, 6.4), dpi: float = 120) -> Figure:
    """A ReleaseResult: (top) kappa / kappa0 against eta = s / sqrt(c_b t) at PROFILE_COUNT times
    of the similarity window, with the similarity solution f(eta); (bottom) the largest kappa /
    kappa0 within half the free length against time [us], the window shaded, 1.428 and the
    measured overshoot marked, the second fracture (if any) as a vertical line."""
    fig = new_figure(figsize, dpi)
    ax_eta, ax_time = fig.subplots(2, 1)
    eta_max = 3.0 * RELEASE_PEAK_ETA
    grid = np.linspace(0.0, eta_max, 400)
    ax_eta.plot(grid, release_curvature_ratio(grid), color="black", linewidth=1.5,
                label="similarity solution f(η)")
    t0, t1 = result.window
    for k, t in enumerate(np.linspace(t0, t1, PROFILE_COUNT)):
        eta, ratio = result.similarity_profile(float(t))
        keep = eta <= eta_max
        ax_eta.plot(eta[keep], ratio[keep], linestyle="none", marker=".", markersize=4,
                    color=f"C{k}", label=f"t = {t * 1e6:.0f} µs")
    ax_eta.axhline(RELEASE_PEAK_RATIO, color="grey", linestyle=":", linewidth=1)
    ax_eta.set_xlim(0.0, eta_max)
    ax_eta.set_xlabel("η = s / √(c_b t)  (s from the freed point)")
    ax_eta.set_ylabel("κ / κ₀")
    ax_eta.legend(fontsize="x-small", loc="lower right")
    ax_eta.set_title(f"release ({result.mode}) at s = {result.position * 100:.3g} cm, "
                     f"κ₀ = {result.initial_curvature:.3g} 1/m", fontsize="small")

    times = result.dynamics.times
    near = result.distances()[1]
    largest = result.dynamics.curvature[:, near].max(axis=1) / result.initial_curvature
    ax_time.plot(times * 1e6, largest, color="C0", label="largest κ / κ₀")
    ax_time.axvspan(t0 * 1e6, t1 * 1e6, color="C2", alpha=0.15, label="similarity window")
    ax_time.axhline(RELEASE_PEAK_RATIO, color="black", linestyle="--", linewidth=1,
                    label=f"similarity peak {RELEASE_PEAK_RATIO:.3f}")
    if math.isfinite(result.overshoot):
        ax_time.plot(result.overshoot_time * 1e6, result.overshoot, marker="*", color="C3",
                     markersize=10, linestyle="none", label=f"overshoot {result.overshoot:.3f}")
    if result.second_fracture is not None:
        ax_time.axvline(result.second_fracture.time * 1e6, color="C3", linestyle=":",
                        label=f"σ_c reached {result.second_fracture.distance * 100:.2g} cm away")
    ax_time.set_xlabel("time after the release t [µs]")
    ax_time.set_ylabel("largest κ / κ₀")
    ax_time.set_ylim(bottom=0.0)
    ax_time.legend(fontsize="x-small", loc="lower right")
    return fig


__all__ = ["plot_release", "PROFILE_COUNT"]
