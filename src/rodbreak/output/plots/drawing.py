"""What every figure shares: figures on an Agg canvas, atomic saving (PNG, PDF), rods drawn as
tubes in their bending plane with cracks opened by a gap, stress colours and scale bars."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from ...solvers.history import material_of, pieces_at
from ..io import atomic_path


STRESS_CMAP = "turbo"

#: Length of the scale bar [m] (the paper's 3 cm).
SCALE_BAR_LENGTH = 0.03

#: Drawn rod diameter / true diameter.
RADIUS_SCALE = 3.0

#: Extra gap drawn between fragments at open cracks [m] when none is given and no radius is known.
GAP = 8e-3

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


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


def add_scale_bar(ax, length: float = SCALE_BAR_LENGTH, loc: str = "lower right",
                  below: bool = False) -> AnchoredSizeBar:
    """A scale bar of length [m] (labelled in cm) on an axes in metres: inside it at loc, or
    (below=True) under its lower right corner, outside the area where data are drawn."""
    anchor = {}
    if below:
        loc = "upper right"
        anchor = {"bbox_to_anchor": (1.0, 0.0), "bbox_transform": ax.transAxes}
    bar = AnchoredSizeBar(ax.transData, length, f"{length * 100:g} cm", loc, frameon=False,
                          pad=0.3, borderpad=0.4, sep=3, size_vertical=0, color="black", **anchor)
    ax.add_artist(bar)
    return bar


def criterion_label(criterion: str | int, unit: str = "MPa", meaning: bool = True) -> str:
    """Axis label of a criterion's stress (name or code; the table model.criteria) in unit, with
    (meaning=True) what it is on a second line: e.g. "effective stress σ [MPa]\n(paper criterion, Eq. 2)"."""
    from ...model.criteria import criterion as table_criterion

    entry = table_criterion(criterion)
    return f"{entry.quantity} [{unit}]" + (f"\n({entry.description})" if meaning else "")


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
                        cmap: str = STRESS_CMAP, label: str = "effective stress σ [MPa]", **kwargs):
    """A colour bar of effective stress [MPa], extended when stresses exceed the scale, sigma_c marked."""
    extend = "max" if np.nanmax(stress) / 1e6 > norm.vmax * (1 + 1e-9) else "neither"
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), extend=extend, **kwargs)
    bar.set_label(label)
    if sigma_c is not None and sigma_c / 1e6 <= norm.vmax * (1 + 1e-9):
        bar.ax.axhline(sigma_c / 1e6, color="black", linewidth=1.5)
        bar.ax.text(1.0, sigma_c / 1e6, " σ_c", transform=bar.ax.get_yaxis_transform(),
                    va="center", ha="left", fontsize="small", clip_on=False)
    return bar


def cell_edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges (n+1,) around sorted cell centres (n,) (midpoints, ends extended by half a cell)."""
    centres = np.asarray(centres, dtype=float)
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[:-1] + centres[1:])
    return np.concatenate(([2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]))

