"""Figures with matplotlib (Agg canvas, no screen); every plot function returns a Figure.

plot_cascade_snapshots (paper Figs. 1b,d and 3a), plot_cascade_history (energies and stress
against time), plot_equilibrium (shape, curvature and stress profile), plot_phase_diagram
(Fig. 1e), plot_quench_scaling (Fig. 2d,e); save_figure writes PNG and/or PDF atomically.
Inputs are SI; axes show convenient units (ms, cm, MPa, mm/s), named in the labels.
Rods are drawn as tubes: thick lines whose width is the rod diameter times radius_scale, as
the paper enlarges its rods; fragments are slid apart by `gap` [m] along the rod at open cracks so that
cracks show ("gaps between fragments enhanced for visualization", Fig. 3).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from .history import (final_link_on, history_stress, material_of, nearest_samples, open_cracks,
                      pieces_at, result_arc_length)
from .io import atomic_path
from .material import ParameterError
from .theory import twist_dissipation_time

STRESS_CMAP = "turbo"
#: Length of the scale bar [m] (the paper's 3 cm).
SCALE_BAR_LENGTH = 0.03
#: Drawn rod diameter / true diameter.
RADIUS_SCALE = 3.0
#: Extra gap drawn between fragments at open cracks [m] when none is given and no radius is known.
GAP = 8e-3
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


# =======================================================================================
# Figure plumbing
# =======================================================================================

def new_figure(figsize: tuple[float, float], dpi: float, layout: str | None = "constrained") -> Figure:
    """A Figure on an Agg canvas (no pyplot state, no screen); figsize [in], dpi [1/in]."""
    fig = Figure(figsize=figsize, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path, dpi: float | None = None) -> list[Path]:
    """Write fig atomically as PNG, PDF or SVG by suffix, or as both PNG and PDF when path is a stem; returns the paths."""
    path = Path(path)
    if path.suffix.lower() in FIGURE_SUFFIXES:
        targets = [path]
    else:
        targets = [path.with_name(path.name + ".png"), path.with_name(path.name + ".pdf")]
    for target in targets:
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=target.suffix.lower()[1:], dpi=dpi or fig.dpi)
    return targets


# =======================================================================================
# Geometry of a drawn rod
# =======================================================================================

@dataclass(frozen=True)
class Plane:
    """A drawing plane: origin (3,) [m] and orthonormal in-plane axes e1, e2 (3,)."""

    origin: np.ndarray
    e1: np.ndarray
    e2: np.ndarray

    def project(self, positions: np.ndarray) -> np.ndarray:
        """In-plane coordinates (..., 2) [m] of points (..., 3) [m]."""
        relative = np.asarray(positions, dtype=float) - self.origin
        return np.stack([relative @ self.e1, relative @ self.e2], axis=-1)


def bending_plane(positions: np.ndarray) -> Plane:
    """The plane of a bent rod (M, 3) [m]: origin mid-chord, e1 along the end-to-end chord, e2 towards the bulge."""
    x = np.asarray(positions, dtype=float)
    chord = x[-1] - x[0]
    if np.linalg.norm(chord) < 1e-12:
        chord = np.linalg.svd(x - x.mean(axis=0))[2][0]
    e1 = chord / np.linalg.norm(chord)
    origin = 0.5 * (x[0] + x[-1])
    off_chord = (x - origin) - np.outer((x - origin) @ e1, e1)
    _, singular, vt = np.linalg.svd(off_chord, full_matrices=False)
    if singular[0] > 1e-9 * max(np.ptp(x @ e1), 1e-12):
        e2 = vt[0] - (vt[0] @ e1) * e1
    else:
        hint = np.array([0.0, 1.0, 0.0]) if abs(e1[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
        e2 = hint - (hint @ e1) * e1
    e2 /= np.linalg.norm(e2)
    if np.mean(off_chord @ e2) < 0:
        e2 = -e2
    return Plane(origin, e1, e2)


@dataclass
class DrawnRod:
    """A rod at one sample, ready to draw: per piece in-plane points (n, 2) [m] and stresses (n,) [Pa]; open-crack marks (c, 2) [m]."""

    pieces: list[np.ndarray]
    stresses: list[np.ndarray]
    cracks: np.ndarray


def drawn_rod(positions: np.ndarray, stress: np.ndarray, open_row: np.ndarray, plane: Plane,
              gap: float = GAP) -> DrawnRod:
    """Project one sample (M, 3) into plane and slide its pieces apart by gap [m] along the rod at each open crack (M-1,)."""
    xy = plane.project(positions)
    ranges = pieces_at(open_row)
    shifts = [np.zeros(2)]
    for (_, last), (first, _) in zip(ranges[:-1], ranges[1:]):
        tangent = (xy[last] - xy[max(last - 1, 0)]) + (xy[min(first + 1, len(xy) - 1)] - xy[first])
        norm = np.linalg.norm(tangent)
        shifts.append(shifts[-1] + (gap * tangent / norm if norm > 0 else np.zeros(2)))
    centre = 0.5 * (shifts[0] + shifts[-1])
    pieces = [xy[first:last + 1] + (shift - centre) for (first, last), shift in zip(ranges, shifts)]
    stresses = [np.asarray(stress[first:last + 1], dtype=float) for first, last in ranges]
    cracks = np.array([0.5 * (pieces[p][-1] + pieces[p + 1][0]) for p in range(len(pieces) - 1)])
    return DrawnRod(pieces, stresses, cracks.reshape(-1, 2))


def default_gap(radius: float, radius_scale: float = RADIUS_SCALE) -> float:
    """Drawn gap between fragments [m]: two drawn diameters, so that cracks show between the round ends."""
    return 4.0 * radius * radius_scale


def tube_segments(pieces: list[np.ndarray], values: list[np.ndarray],
                  subdivisions: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Line segments (n, 2, 2) along the pieces, each edge cut into subdivisions, and their values (n,) interpolated linearly between the vertices."""
    segments, colours = [], []
    fraction = np.linspace(0.0, 1.0, subdivisions + 1)
    for xy, value in zip(pieces, values):
        if len(xy) < 2:
            continue
        nodes = xy[:-1, None, :] + fraction[None, :, None] * (xy[1:] - xy[:-1])[:, None, :]
        nodes = np.concatenate([nodes[:, :-1].reshape(-1, 2), xy[-1:]])
        centre = 0.5 * (fraction[:-1] + fraction[1:])
        value = np.asarray(value, dtype=float)
        colour = (value[:-1, None] + centre[None, :] * (value[1:] - value[:-1])[:, None]).ravel()
        segments.append(np.stack([nodes[:-1], nodes[1:]], axis=1))
        colours.append(colour)
    if not segments:
        return np.zeros((0, 2, 2)), np.zeros(0)
    return np.concatenate(segments), np.concatenate(colours)


def points_per_metre(ax) -> float:
    """Display scale of an equal-aspect axes after its limits are set [pt/m]."""
    ax.apply_aspect()
    width_in = ax.get_position().width * ax.figure.get_figwidth()
    x0, x1 = ax.get_xlim()
    return width_in * 72.0 / abs(x1 - x0)


def tube_width(ax, radius: float, radius_scale: float = RADIUS_SCALE) -> float:
    """Line width [pt] that draws a rod of radius [m] enlarged radius_scale times on ax."""
    return 2.0 * radius * radius_scale * points_per_metre(ax)


def add_tube(ax, drawn: DrawnRod, norm: Normalize, cmap: str = STRESS_CMAP,
             linewidth: float = 4.0) -> LineCollection:
    """Draw a DrawnRod on ax as a tube of linewidth [pt] coloured by stress [MPa] (round caps and joins)."""
    tube = LineCollection([], cmap=cmap, norm=norm, linewidths=linewidth, capstyle="round",
                          joinstyle="round", zorder=2)
    ax.add_collection(tube)
    update_tube(tube, drawn)
    return tube


def update_tube(tube: LineCollection, drawn: DrawnRod) -> None:
    """Show another sample of the rod in a tube drawn by add_tube (same colour scale)."""
    segments, values = tube_segments(drawn.pieces, drawn.stresses)
    tube.set_segments(segments)
    tube.set_array(values / 1e6)


def crack_marker_size(ax, gap: float, linewidth: float) -> float:
    """Scatter size [pt^2] of a circle around an open crack drawn gap [m] wide with tubes of linewidth [pt]."""
    return (gap * points_per_metre(ax) + 2.0 * linewidth) ** 2


def add_scale_bar(ax, length: float = SCALE_BAR_LENGTH, loc: str = "lower right") -> AnchoredSizeBar:
    """A scale bar of length [m] (labelled in cm) on an axes in metres."""
    bar = AnchoredSizeBar(ax.transData, length, f"{length * 100:g} cm", loc, frameon=False,
                          pad=0.3, borderpad=0.4, sep=3, size_vertical=0, color="black")
    ax.add_artist(bar)
    return bar


def critical_stress_of(result) -> float | None:
    """sigma_c [Pa] of a result (its own, else the material's), None if neither has one."""
    sigma_c = getattr(result, "sigma_c", None)
    if sigma_c is None:
        sigma_c = material_of(result).critical_stress
    return None if sigma_c is None else float(sigma_c)


def stress_norm(stress: np.ndarray, sigma_c: float | None, stress_max: float | None = None) -> Normalize:
    """Colour scale [MPa] from 0 to stress_max [Pa] (default sigma_c, else the largest stress)."""
    top = stress_max or sigma_c or float(np.nanmax(stress))
    return Normalize(0.0, top / 1e6)


def add_stress_colorbar(fig: Figure, norm: Normalize, stress: np.ndarray, sigma_c: float | None,
                        cmap: str = STRESS_CMAP, **kwargs):
    """A colour bar of effective stress [MPa], extended when stresses exceed the scale, sigma_c marked."""
    extend = "max" if np.nanmax(stress) / 1e6 > norm.vmax * (1 + 1e-9) else "neither"
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), extend=extend, **kwargs)
    bar.set_label("effective stress σ [MPa]")
    if sigma_c is not None and sigma_c / 1e6 <= norm.vmax * (1 + 1e-9):
        bar.ax.axhline(sigma_c / 1e6, color="black", linewidth=1.5)
        bar.ax.text(1.0, sigma_c / 1e6, " σ_c", transform=bar.ax.get_yaxis_transform(),
                    va="center", ha="left", fontsize="small", clip_on=False)
    return bar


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
    """A one-line description of a cascade: fragments, sigma_c, lambda."""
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
    return ", ".join(parts)


# =======================================================================================
# Cascades
# =======================================================================================

def plot_cascade_snapshots(result, times=None, *, n_snapshots: int = 5, gap: float | None = None,
                           radius_scale: float = RADIUS_SCALE, stress_max: float | None = None,
                           figsize: tuple[float, float] | None = None, dpi: float = 150) -> Figure:
    """The rod at a few times [s] (default: from the first fracture to past the last) in its bending
    plane, stacked downwards (paper Figs. 1b,d, 3a): tubes coloured by effective stress [MPa],
    fragments slid gap [m] apart (default two drawn diameters; 0 for true positions) with open
    cracks circled, times in ms, a 3 cm scale bar."""
    if int(n_snapshots) != n_snapshots or n_snapshots < 1:
        raise ParameterError(f"n_snapshots must be an integer >= 1, got {n_snapshots!r}")
    wanted = default_snapshot_times(result, n_snapshots) if times is None else times
    index = nearest_samples(result.times, wanted)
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
    ax.set_aspect("equal")
    ax.set_xlim(low[0] - 0.02 * width, high[0] + 0.02 * width)
    ax.set_ylim(high[1] - step * len(index) - 0.02 * height, high[1] + 0.25 * step)
    ax.set_axis_off()
    sigma_c = critical_stress_of(result)
    norm = stress_norm(stress[index], sigma_c, stress_max)
    linewidth = tube_width(ax, material_of(result).radius, radius_scale)
    for row, (k, rod) in enumerate(zip(index, drawn)):
        shift = np.array([0.0, -row * step])
        moved = DrawnRod([p + shift for p in rod.pieces], rod.stresses, rod.cracks + shift)
        add_tube(ax, moved, norm, linewidth=linewidth)
        if len(moved.cracks):
            ax.scatter(moved.cracks[:, 0], moved.cracks[:, 1], s=crack_marker_size(ax, gap, linewidth),
                       facecolors="none", edgecolors="black", linewidths=0.8, zorder=3)
        ax.text(low[0], high[1] + shift[1], f"t = {result.times[k] * 1e3:.3g} ms",
                ha="left", va="top", fontsize="small")
    add_scale_bar(ax)
    add_stress_colorbar(fig, norm, stress[index], sigma_c, ax=ax, shrink=0.4, aspect=15, pad=0.02)
    ax.set_title(fragment_caption(result) + f"\nrod diameter ×{radius_scale:g}, gaps +{gap * 1e3:g} mm,"
                 " circles: open cracks", fontsize="small")
    return fig


def plot_cascade_history(result, *, figsize: tuple[float, float] = (7.0, 7.5), dpi: float = 120) -> Figure:
    """History of a cascade against time [ms]: energies [mJ]; peak stress / sigma_c; a space-time
    map of sigma / sigma_c over arc length [cm]; fracture events marked in every panel."""
    from .history import ENERGY_NAMES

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

    t_edges = _cell_edges(times_ms)
    s_edges = _cell_edges(arc_cm)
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


def _cell_edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges (n+1,) around sorted cell centres (n,) (midpoints, ends extended by half a cell)."""
    centres = np.asarray(centres, dtype=float)
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[:-1] + centres[1:])
    return np.concatenate(([2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]))


# =======================================================================================
# Equilibrium
# =======================================================================================

def plot_equilibrium(eq, *, sigma_c: float | None = None, radius_scale: float = RADIUS_SCALE,
                     figsize: tuple[float, float] = (6.4, 7.0), dpi: float = 120) -> Figure:
    """An Equilibrium: its shape in the bending plane [cm] coloured by stress, curvature [1/m]
    (and twist density [rad/m]) and effective stress [MPa] against arc length [cm], sigma_c
    (argument, else the material's) and the peak marked."""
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
    add_stress_colorbar(fig, norm, eq.stress, sigma_c, cax=ax_shape.inset_axes([1.03, 0.0, 0.03, 1.0]))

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
    ax_stress.set_ylabel(f"effective stress σ [MPa] ({eq.criterion})")
    ax_stress.set_xlabel("arc length s [cm]")
    ax_stress.set_ylim(bottom=0)
    return fig


# =======================================================================================
# Phase diagram and quench scaling
# =======================================================================================

def _xy_arrays(name: str, line) -> tuple[np.ndarray, np.ndarray]:
    """A (x, y) pair of equal-length 1-d arrays (ParameterError otherwise)."""
    try:
        x, y = (np.asarray(v, dtype=float).ravel() for v in line)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a pair of arrays (x, y), got {line!r}") from None
    if x.size != y.size or x.size < 2:
        raise ParameterError(f"{name} must be two arrays of the same length >= 2, got {x.size} and {y.size}")
    return x, y


def plot_phase_diagram(twist_deg, kappa_c, n_fragments, *, kappa_err=None,
                       critical_line=None, binary_line=None, figsize: tuple[float, float] = (6.0, 4.5),
                       dpi: float = 120) -> Figure:
    """Mean fragment number (colour) over twist [deg] and kappa_c [1/m] (paper Fig. 1e):
    critical_line (twist_deg, kappa_c) e.g. Eq. 3, drawn solid; binary_line (twist_deg, kappa)
    e.g. Eq. 7, dashed, the binary region below it (and below critical_line) shaded."""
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
    ax.legend(fontsize="x-small", loc="upper right")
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
