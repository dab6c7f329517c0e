"""Figures of a cascade: snapshots of the rod coloured by stress (paper Figs. 1b,d and 3a) and the
history of energies and peak stress against time."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from ...solvers.history import (ENERGY_NAMES, final_link_on, history_stress, material_of, nearest_samples,
                                open_cracks, result_arc_length)
from ...errors import ParameterError
from ...model.theory import twist_dissipation_time

from .drawing import (RADIUS_SCALE, STRESS_CMAP, DrawnRod, add_scale_bar, add_stress_colorbar, add_tube,
                      bending_plane, cell_edges, crack_marker_size, critical_stress_of, default_gap,
                      drawn_rod, new_figure, stress_norm, tube_width)


def default_snapshot_times(result, n_snapshots: int) -> np.ndarray:
    """n times [s] from the first fracture to 1.5 times the last one (for a single crack: to twice T_theta^diss = 2 L / c_theta)."""
    times = np.asarray(result.times, dtype=float)
    events = list(getattr(result, "events", None) or [])
    start = events[0].time if events else times[0]
    last = max((e.time for e in events), default=start)
    if last > start:
        end = min(times[-1], start + 1.5 * (last - start))
    else:
        end = min(times[-1], start + 2.0 * twist_dissipation_time(material_of(result)))
    return np.linspace(max(start, times[0]), end, int(n_snapshots))


def fragment_caption(result) -> str:
    """A one-line description of a cascade: fragments, sigma_c, lambda, twist (and a quench's speed)."""
    parts = []
    n_pieces = int(np.count_nonzero(~final_link_on(result))) + 1
    parts.append(f"{n_pieces} piece{'s' if n_pieces != 1 else ''}")
    sigma_c = critical_stress_of(result)
    if sigma_c is not None:
        parts.append(f"σ_c = {sigma_c / 1e6:.3g} MPa")
    lam = getattr(result, "min_fragment_length", None)
    if lam is None:
        lam = (getattr(result, "attrs", None) or {}).get("min_fragment_length")
    if lam is not None:
        parts.append(f"λ = {lam * 100:.3g} cm")
    twist = (getattr(result, "settings", None) or {}).get("twist")
    if twist is not None:
        parts.append(f"Tw = {np.degrees(twist):.0f}°")
    speed = (getattr(result, "settings", None) or {}).get("speed")
    if speed is not None:
        parts.append(f"quench v = {speed * 1e3:.3g} mm/s")
    return ", ".join(parts)


def plot_cascade_snapshots(result, times=None, *, n_snapshots: int = 5, gap: float | None = None,
                           radius_scale: float = RADIUS_SCALE, stress_max: float | None = None,
                           figsize: tuple[float, float] | None = None, dpi: float = 150) -> Figure:
    """The rod at a few times [s] (default: from the first fracture to past the last, each sample
    once) in its bending plane, stacked downwards (paper Figs. 1b,d, 3a): tubes coloured by
    effective stress [MPa], fragments slid gap [m] apart (default two drawn diameters; 0 for true
    positions) with open cracks circled; times in ms in a column left of the rods, a 3 cm scale
    bar under the last one (neither can cover a rod)."""
    if int(n_snapshots) != n_snapshots or n_snapshots < 1:
        raise ParameterError(f"n_snapshots must be an integer >= 1, got {n_snapshots!r}")
    if times is None:
        index = nearest_samples(result.times, default_snapshot_times(result, n_snapshots))
        index = index[np.sort(np.unique(index, return_index=True)[1])]
    else:
        index = nearest_samples(result.times, times)
    gap = default_gap(material_of(result).radius, radius_scale) if gap is None else float(gap)
    stress = history_stress(result)
    opened = open_cracks(result)
    plane = bending_plane(result.positions[0])
    drawn = [drawn_rod(result.positions[k], stress[k], opened[k], plane, gap) for k in index]
    all_xy = np.concatenate([np.concatenate(d.pieces) for d in drawn])
    radius = material_of(result).radius * radius_scale
    low, high = all_xy.min(axis=0) - radius, all_xy.max(axis=0) + radius
    width, height = high - low
    step = height + max(0.35 * height, 0.012)
    aspect = (step * len(index)) / width
    if figsize is None:
        figsize = (6.4, float(np.clip(5.0 * aspect + 1.0, 2.5, 12.0)))
    fig = new_figure(figsize, dpi)
    ax = fig.add_subplot()
    # anchored left, the drawn box starts where the layout put the axes, so the layout makes room
    # for the labels left of it
    ax.set_aspect("equal", anchor="W")
    ax.set_xlim(low[0] - 0.02 * width, high[0] + 0.02 * width)
    ax.set_ylim(low[1] - step * (len(index) - 1) - 0.02 * height, high[1] + 0.02 * height)
    ax.set_axis_off()
    sigma_c = critical_stress_of(result)
    norm = stress_norm(stress[index], sigma_c, stress_max)
    linewidth = tube_width(ax, material_of(result).radius, radius_scale)
    # time labels sit left of the axes (x in axes fractions), each level with the middle of its row
    label_column = blended_transform_factory(ax.transAxes, ax.transData)
    for row, (k, rod) in enumerate(zip(index, drawn)):
        shift = np.array([0.0, -row * step])
        moved = DrawnRod([p + shift for p in rod.pieces], rod.stresses, rod.cracks + shift)
        add_tube(ax, moved, norm, linewidth=linewidth)
        if len(moved.cracks):
            ax.scatter(moved.cracks[:, 0], moved.cracks[:, 1], s=crack_marker_size(ax, gap, linewidth),
                       facecolors="none", edgecolors="black", linewidths=0.8, zorder=3)
        ax.text(-0.01, 0.5 * (low[1] + high[1]) + shift[1], f"t = {result.times[k] * 1e3:.3g} ms",
                transform=label_column, ha="right", va="center", fontsize="small")
    add_scale_bar(ax, below=True)
    add_stress_colorbar(fig, norm, stress[index], sigma_c, ax=ax, shrink=0.4, aspect=15, pad=0.02,
                        panchor=False)
    ax.set_title(fragment_caption(result) + f"\nrod diameter ×{radius_scale:g}, gaps +{gap * 1e3:g} mm,"
                 " circles: open cracks", fontsize="small")
    return fig


def plot_cascade_history(result, *, figsize: tuple[float, float] = (7.0, 7.5), dpi: float = 120) -> Figure:
    """History of a cascade against time [ms]: energies [mJ]; peak stress / sigma_c; a space-time
    map of sigma / sigma_c over arc length [cm]; fracture events marked in every panel."""
    times_ms = np.asarray(result.times) * 1e3
    names = list(getattr(result, "energy_names", ENERGY_NAMES))
    energies = np.asarray(result.energies) * 1e3
    column = {name: energies[:, names.index(name)] for name in names}
    stress = history_stress(result)
    sigma_c = critical_stress_of(result) or float(np.nanmax(stress))
    events = list(getattr(result, "events", None) or [])
    arc_cm = result_arc_length(result) * 100

    fig = new_figure(figsize, dpi)
    axes = fig.subplots(3, 2, sharex="col", gridspec_kw={"width_ratios": [1.0, 0.03]})
    for spare in axes[:2, 1]:
        spare.set_axis_off()
    ax_energy, ax_peak, ax_map = axes[:, 0]
    kinetic = column["kinetic_translational"] + column["kinetic_rotational"]
    elastic = column["stretch"] + column["bend"] + column["twist"]
    ax_energy.plot(times_ms, kinetic, label="kinetic")
    ax_energy.plot(times_ms, column["bend"], label="bending")
    ax_energy.plot(times_ms, column["twist"], label="twist")
    ax_energy.plot(times_ms, kinetic + elastic, color="black", label="kinetic + elastic")
    ax_energy.plot(times_ms, column["dissipated"], color="grey", linestyle="--",
                   label="dissipated (twist damping)")
    ax_energy.set_ylabel("energy [mJ]")
    ax_energy.legend(fontsize="x-small", ncols=2, loc="best")
    ax_energy.set_title(fragment_caption(result), fontsize="small")

    ax_peak.plot(times_ms, np.nanmax(stress, axis=1) / sigma_c, color="C3")
    ax_peak.axhline(1.0, color="black", linestyle=":", linewidth=1)
    ax_peak.set_ylabel("max σ / σ_c")

    t_edges = cell_edges(times_ms)
    s_edges = cell_edges(arc_cm)
    mesh = ax_map.pcolormesh(t_edges, s_edges, (stress / sigma_c).T, cmap=STRESS_CMAP,
                             vmin=0.0, vmax=1.0, shading="flat", rasterized=True)
    fig.colorbar(mesh, cax=axes[2, 1], extend="max" if np.nanmax(stress) > sigma_c else "neither",
                 label="σ / σ_c")
    ax_map.set_ylabel("arc length s [cm]")
    ax_map.set_xlabel("time t [ms]")
    if events:
        t_events = np.array([e.time for e in events]) * 1e3
        ax_map.scatter(t_events, [e.position * 100 for e in events], s=60, marker="o",
                       facecolors="none", edgecolors="white", linewidths=1.5, label="fracture")
        ax_map.legend(fontsize="x-small", loc="upper right")
        for ax in (ax_energy, ax_peak):
            for t in np.unique(t_events):
                ax.axvline(t, color="grey", linewidth=0.8, linestyle=":")
    return fig

