"""Movies of a cascade, a quench (paper Movies 3 and 4) or a dynamics run: MP4 (imageio with its
ffmpeg plugin) or GIF (Pillow), by suffix.

Each frame shows the rod in its bending plane (fixed over the movie) as a tube whose width is the
diameter times radius_scale, coloured by effective stress with a colour bar; pieces slid apart at
open cracks (circled), a 3 cm scale bar and a time stamp in ms (for a quench also the end
distance D, which shrinks at the quench speed). Frames are drawn on an Agg canvas. A long
history (a quench loads for a bending period before a cascade of a fraction of a millisecond)
is shown by default_frames: every sample of the cascade, fewer of the loading and the aftermath.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import imageio.v2 as imageio
import numpy as np
from matplotlib.figure import Figure

from ..solvers.history import history_stress, material_of, open_cracks, sample_indices
from .io import atomic_path
from ..errors import ParameterError
from .plots import (RADIUS_SCALE, DrawnRod, add_scale_bar, add_stress_colorbar, add_tube, bending_plane,
                    crack_marker_size, critical_stress_of, default_gap, default_snapshot_times, drawn_rod,
                    fragment_caption, new_figure, stress_norm, tube_width, update_tube)

MOVIE_SUFFIXES = (".mp4", ".gif")

#: most frames of a movie whose frames are not chosen (frames=None)
MAX_FRAMES = 300


def _spread(indices: np.ndarray, count: int) -> np.ndarray:
    """At most count of the indices (n,), evenly spread from the first to the last."""
    if count <= 0 or indices.size == 0:
        return indices[:0]
    if indices.size <= count:
        return indices
    return indices[np.unique(np.round(np.linspace(0, indices.size - 1, count)).astype(int))]


def default_frames(result, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Sample indices (F,) of a movie whose frames are not chosen: every sample of a history of at
    most max_frames; of a longer one, every sample of the cascade (from the last sample before the
    first fracture to default_snapshot_times' end, spread over at most half of max_frames) and the
    rest spread evenly, half over the loading before it and half over the time after it (a quench
    loads for a bending period, tens of ms, before a cascade of a fraction of a ms); a longer
    history without fractures: max_frames spread evenly."""
    n = len(result.times)
    if int(max_frames) != max_frames or max_frames < 1:
        raise ParameterError(f"max_frames must be an integer >= 1, got {max_frames!r}")
    if n <= max_frames:
        return np.arange(n)
    if not getattr(result, "events", None):
        return sample_indices(n, int(max_frames))
    times = np.asarray(result.times, dtype=float)
    start, end = default_snapshot_times(result, 2)
    first = max(int(np.searchsorted(times, start, side="left")) - 1, 0)
    last = max(int(np.searchsorted(times, end, side="right")) - 1, first)
    cascade = _spread(np.arange(first, last + 1), int(max_frames) // 2)
    rest = int(max_frames) - cascade.size
    before = _spread(np.arange(0, first), rest // 2)
    after = _spread(np.arange(last + 1, n), rest - before.size)
    return np.concatenate([before, cascade, after])


def end_distances(result, index: np.ndarray) -> np.ndarray:
    """Distance between the first and the last vertex [m] at the samples index (F,)."""
    positions = np.asarray(result.positions)
    return np.linalg.norm(positions[index, -1] - positions[index, 0], axis=-1)


def moving_ends(result) -> bool:
    """Whether the result's ends move during the run (a quench: its settings carry a speed)."""
    settings = getattr(result, "settings", None) or {}
    return settings.get("speed") is not None


def frame_shape(figsize: tuple[float, float], dpi: float) -> tuple[int, int]:
    """(height, width) [px] of the movie frames: figsize [in] times dpi, rounded up to even numbers (H.264 needs them)."""
    width, height = (int(round(v * dpi)) for v in figsize)
    return height + height % 2, width + width % 2


def _pad_even(frame: np.ndarray) -> np.ndarray:
    """Pad an RGB frame (H, W, 3) with white to even height and width."""
    height, width = frame.shape[:2]
    if height % 2 == 0 and width % 2 == 0:
        return frame
    return np.pad(frame, ((0, height % 2), (0, width % 2), (0, 0)), constant_values=255)


def fit_view(low: np.ndarray, high: np.ndarray, box_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Widen the view low..high (2,) [m] about its centre until height / width equals box_ratio."""
    centre, size = 0.5 * (low + high), high - low
    if size[1] / size[0] < box_ratio:
        size = np.array([size[0], size[0] * box_ratio])
    else:
        size = np.array([size[1] / box_ratio, size[1]])
    return centre - 0.5 * size, centre + 0.5 * size


@dataclass
class MovieScene:
    """A movie's figure with a fixed view: fig, ax (axes in metres), the sample index (F,) of each
    frame, the artists draw() updates (tube, cracks, stamp: drawn over a background rendered
    once, the rest of the figure), and a note per frame (empty: none)."""

    fig: Figure
    ax: object
    index: np.ndarray
    drawn: list[DrawnRod]
    times: np.ndarray
    tube: object
    cracks: object
    stamp: object
    notes: list[str] = field(default_factory=list)
    background: object = None

    def draw(self, frame: int) -> np.ndarray:
        """Render frame number `frame` (0..F-1) as an RGB image (H, W, 3) uint8, padded to even size."""
        rod = self.drawn[frame]
        update_tube(self.tube, rod)
        self.cracks.set_offsets(rod.cracks)
        n_pieces = len(rod.pieces)
        note = f"\n{self.notes[frame]}" if self.notes else ""
        self.stamp.set_text(f"t = {self.times[self.index[frame]] * 1e3:6.3f} ms\n"
                            f"{n_pieces} piece{'s' if n_pieces != 1 else ''}{note}")
        canvas = self.fig.canvas
        moving = (self.tube, self.cracks, self.stamp)
        if self.background is None:
            for artist in moving:
                artist.set_animated(True)  # left out of the full draw: the static background
            canvas.draw()
            self.background = canvas.copy_from_bbox(self.fig.bbox)
        canvas.restore_region(self.background)
        for artist in moving:
            self.ax.draw_artist(artist)
        return _pad_even(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())


def movie_scene(result, frames=None, *, figsize: tuple[float, float] = (8.0, 4.5),
                dpi: float = 100, radius_scale: float = RADIUS_SCALE, gap: float | None = None,
                stress_max: float | None = None) -> MovieScene:
    """Lay out a movie of the chosen samples (frames: None for default_frames, an int count spread
    evenly, or sample indices): the view holds every frame's rod (pieces slid gap [m] apart) and
    stays fixed; with moving ends (a quench) each frame also states the end distance D [cm]."""
    index = default_frames(result) if frames is None else sample_indices(len(result.times), frames)
    material = material_of(result)
    gap = default_gap(material.radius, radius_scale) if gap is None else float(gap)
    stress = history_stress(result)
    opened = open_cracks(result)
    plane = bending_plane(result.positions[0])
    drawn = [drawn_rod(result.positions[k], stress[k], opened[k], plane, gap) for k in index]
    all_xy = np.concatenate([np.concatenate(d.pieces) for d in drawn])
    margin = 0.06 * float(np.ptp(all_xy[:, 0])) + material.radius * radius_scale
    low, high = all_xy.min(axis=0) - margin, all_xy.max(axis=0) + margin

    fig = new_figure(figsize, dpi, layout=None)
    box = (0.02, 0.04, 0.80, 0.82)
    ax = fig.add_axes(box)
    cax = fig.add_axes((0.86, 0.12, 0.025, 0.70))
    low, high = fit_view(low, high, box[3] * figsize[1] / (box[2] * figsize[0]))
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    sigma_c = critical_stress_of(result)
    norm = stress_norm(stress[index], sigma_c, stress_max)
    add_stress_colorbar(fig, norm, stress[index], sigma_c, cax=cax)
    add_scale_bar(ax)
    fig.suptitle(fragment_caption(result), fontsize="medium", y=0.97)
    fig.text(0.02, 0.03, f"rod diameter ×{radius_scale:g}, gaps +{gap * 1e3:.3g} mm at open cracks",
             fontsize="x-small", color="dimgrey")
    linewidth = tube_width(ax, material.radius, radius_scale)
    tube = add_tube(ax, drawn[0], norm, linewidth=linewidth)
    cracks = ax.scatter(np.zeros(0), np.zeros(0), s=crack_marker_size(ax, gap, linewidth),
                        facecolors="none", edgecolors="black", linewidths=0.8, zorder=3)
    stamp = ax.text(0.01, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                    fontsize="large", family="monospace")
    notes = ([f"D = {d * 100:5.2f} cm" for d in end_distances(result, index)]
             if moving_ends(result) else [])
    return MovieScene(fig, ax, index, drawn, np.asarray(result.times), tube, cracks, stamp, notes)


def render_frames(result, frames=None, **options) -> Iterator[np.ndarray]:
    """RGB frames (H, W, 3) uint8 (frame_shape) of the chosen samples; options as for movie_scene."""
    scene = movie_scene(result, frames, **options)
    for frame in range(len(scene.index)):
        yield scene.draw(frame)


def write_movie(result, path, *, fps: float = 20.0, frames=None, dpi: float = 100,
                figsize: tuple[float, float] = (8.0, 4.5), radius_scale: float = RADIUS_SCALE,
                gap: float | None = None, stress_max: float | None = None) -> Path:
    """Write a movie of a cascade, quench or dynamics result (atomically): .mp4 (H.264) or .gif by
    suffix, fps [1/s], frames None (default_frames: every sample up to MAX_FRAMES, else the
    cascade in full and the rest thinned), a count spread evenly, or sample indices; frame size
    frame_shape(figsize, dpi)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MOVIE_SUFFIXES:
        raise ParameterError(f"movie path must end in one of {MOVIE_SUFFIXES}, got {str(path)!r}")
    fps = float(fps)
    if not np.isfinite(fps) or fps <= 0:
        raise ParameterError(f"fps must be > 0 frames/s, got {fps!r}")
    images = render_frames(result, frames, figsize=figsize, dpi=dpi, radius_scale=radius_scale,
                           gap=gap, stress_max=stress_max)
    with atomic_path(path) as tmp:
        if suffix == ".mp4":
            writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                        pixelformat="yuv420p", quality=8, macro_block_size=1,
                                        ffmpeg_log_level="error")
        else:
            writer = imageio.get_writer(tmp, format="GIF", mode="I", duration=1000.0 / fps, loop=0)
        with writer:
            for image in images:
                writer.append_data(image)
    return path
