"""Figures (rodbreak.output.plots) and movies (rodbreak.output.movie)."""

import imageio.v2 as imageio
import numpy as np
from matplotlib.collections import LineCollection
import pytest
from PIL import Image

import rodbreak as rb
from rodbreak.output import movie, plots
from rodbreak.model import theory
from rodbreak.solvers.cascade import replay
from rodbreak.solvers.history import history_stress, open_cracks
from rodbreak.errors import ParameterError
from rodbreak.solvers.statics import equilibrium


@pytest.fixture(scope="module")
def cascade():
    """Zero-twist replay with the paper's model and mesh (fast): 4 pieces."""
    return replay(rb.spaghetti(), 0.18, 0.0, min_fragment_length=0.036, fracture_model="paper",
                  n_elements=50)


@pytest.fixture(scope="module")
def binary():
    """Twisted replay (Tw about 2 pi) with the paper's model and mesh: 2 pieces."""
    return replay(rb.spaghetti(), 0.2396, 6.283, min_fragment_length=0.036, fracture_model="paper",
                  n_elements=50)


def png_shape(path):
    with Image.open(path) as image:
        return image.size[1], image.size[0]


def only_files(folder):
    return sorted(p.name for p in folder.iterdir())


# --- geometry ----------------------------------------------------------------------------

def test_bending_plane_of_a_tilted_arch():
    s = np.linspace(0.0, np.pi, 41)
    arch = np.stack([0.1 * np.cos(s), 0.05 * np.sin(s), np.zeros_like(s)], axis=1)[::-1]
    c, t = np.cos(0.7), np.sin(0.7)
    rotation = np.array([[1, 0, 0], [0, c, -t], [0, t, c]]) @ np.array([[c, -t, 0], [t, c, 0], [0, 0, 1]])
    moved = arch @ rotation.T + np.array([1.0, 2.0, 3.0])
    plane = plots.bending_plane(moved)
    xy = plane.project(moved)
    np.testing.assert_allclose(xy, arch[:, :2], atol=1e-12)  # chord along +x, bulge towards +y


def test_drawn_rod_splits_pieces_and_opens_gaps(cascade):
    plane = plots.bending_plane(cascade.positions[0])
    opened = open_cracks(cascade)
    stress = history_stress(cascade)
    last = cascade.times.size - 1
    n_cracks = len(cascade.events)
    assert n_cracks >= 2  # a cascade, so that the gaps below are several
    true = plots.drawn_rod(cascade.positions[last], stress[last], opened[last], plane, gap=0.0)
    assert len(true.pieces) == n_cracks + 1 and len(true.cracks) == n_cracks
    np.testing.assert_allclose(np.concatenate(true.pieces), plane.project(cascade.positions[last]))
    wide = plots.drawn_rod(cascade.positions[last], stress[last], opened[last], plane, gap=0.01)
    for p in range(n_cracks):  # each crack opens by 1 cm more, along the rod there
        extra = (wide.pieces[p + 1][0] - wide.pieces[p][-1]) - (true.pieces[p + 1][0] - true.pieces[p][-1])
        along = true.pieces[p][-1] - true.pieces[p][-2]
        assert np.linalg.norm(extra) == pytest.approx(0.01)
        assert abs(np.dot(extra, along)) / np.linalg.norm(along) > 0.009
    for p, mark in enumerate(wide.cracks):  # the circles sit in the middle of each gap
        np.testing.assert_allclose(mark, 0.5 * (wide.pieces[p][-1] + wide.pieces[p + 1][0]))
    np.testing.assert_allclose(np.mean([wide.pieces[0][0], wide.pieces[-1][-1]], axis=0),
                               np.mean([true.pieces[0][0], true.pieces[-1][-1]], axis=0))
    first = plots.drawn_rod(cascade.positions[0], stress[0], opened[0], plane, gap=0.01)
    # pieces = 1 + the cracks open at the first sample (the first crack opens at t = 0)
    open_at_start = sum(e.time <= cascade.times[0] for e in cascade.events)
    assert 0 < open_at_start < n_cracks and len(first.pieces) == 1 + open_at_start


def test_tube_segments_interpolate_the_vertex_values():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    segments, values = plots.tube_segments([xy], [np.array([0.0, 1.0, 3.0])], subdivisions=2)
    assert segments.shape == (4, 2, 2)
    np.testing.assert_allclose(values, [0.25, 0.75, 1.5, 2.5])
    np.testing.assert_allclose(segments[:, 0], [[0, 0], [0.5, 0], [1, 0], [1, 1]])
    np.testing.assert_allclose(segments[-1, 1], [1, 2])


# --- figures -----------------------------------------------------------------------------

def test_snapshots_png_size_and_content(cascade, tmp_path):
    fig = plots.plot_cascade_snapshots(cascade, n_snapshots=3, figsize=(4.0, 5.0), dpi=50)
    tubes = [c for c in fig.axes[0].collections if isinstance(c, LineCollection)]
    assert len(tubes) == 3
    # the last snapshot is the sample nearest 1.5 times the last crack time (after the first at t = 0);
    # its tube colours are the stress [MPa] interpolated linearly to the midpoints of 4 sub-segments per
    # unbroken edge, so the largest is 7/8 of the larger plus 1/8 of the smaller end value of some edge
    first, last = cascade.events[0].time, cascade.events[-1].time
    k = int(np.argmin(np.abs(cascade.times - (first + 1.5 * (last - first)))))
    unbroken = ~open_cracks(cascade)[k]
    a, b = cascade.stress[k][:-1][unbroken], cascade.stress[k][1:][unbroken]
    expected = np.max(7 / 8 * np.maximum(a, b) + 1 / 8 * np.minimum(a, b)) / 1e6
    assert tubes[-1].get_array().max() == pytest.approx(expected, rel=1e-12)
    (path,) = plots.save_figure(fig, tmp_path / "snap.png")
    assert png_shape(path) == (250, 200) and path.stat().st_size > 1000
    fig = plots.plot_cascade_snapshots(cascade, [0.0, 1.04e-4, 2.96e-4], dpi=20)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == ["t = 0 ms", "t = 0.1 ms", "t = 0.3 ms"]  # nearest samples (every 10 us)
    assert only_files(tmp_path) == ["snap.png"]


def test_save_figure_stem_writes_png_and_pdf(cascade, tmp_path):
    fig = plots.plot_cascade_history(cascade, figsize=(5.0, 6.0), dpi=40)
    paths = plots.save_figure(fig, tmp_path / "history")
    assert [p.name for p in paths] == ["history.png", "history.pdf"]
    assert png_shape(paths[0]) == (240, 200)
    assert paths[1].read_bytes().startswith(b"%PDF")
    (pdf,) = plots.save_figure(fig, tmp_path / "only.pdf")
    assert pdf.read_bytes()[:4] == b"%PDF"
    assert only_files(tmp_path) == ["history.pdf", "history.png", "only.pdf"]


def test_failing_save_figure_keeps_the_old_file(cascade, tmp_path):
    target = tmp_path / "fig.png"
    target.write_bytes(b"old figure")
    fig = plots.new_figure((2, 2), 20)

    def broken(path, **kwargs):
        with open(path, "wb") as handle:
            handle.write(b"half a PNG")
        raise RuntimeError("renderer died")

    fig.savefig = broken
    with pytest.raises(RuntimeError, match="renderer"):
        plots.save_figure(fig, target)
    assert target.read_bytes() == b"old figure"
    assert only_files(tmp_path) == ["fig.png"]


def test_binary_snapshots_and_history(binary, tmp_path):
    fig = plots.plot_cascade_snapshots(binary, figsize=(5.0, 4.0), dpi=40)
    assert png_shape(plots.save_figure(fig, tmp_path / "s.png")[0]) == (160, 200)
    fig = plots.plot_cascade_history(binary, dpi=30)  # default figsize (7.0, 7.5) inches
    assert png_shape(plots.save_figure(fig, tmp_path / "h.png")[0]) == (round(7.5 * 30), round(7.0 * 30))


def test_equilibrium_figure(tmp_path):
    eq = equilibrium(rb.spaghetti(), 0.2, 3.0, n_elements=20)
    fig = plots.plot_equilibrium(eq, figsize=(5.0, 6.0), dpi=40)
    assert len(fig.axes) >= 4  # shape, curvature (+ twist density), stress, colour bar
    (path,) = plots.save_figure(fig, tmp_path / "eq.png")
    assert png_shape(path) == (240, 200)


def test_phase_diagram_and_quench_figures(tmp_path):
    material = rb.spaghetti()
    twist = np.linspace(0.0, theory.yield_twist(material), 50)
    critical = theory.critical_curve(twist, material)
    line = theory.binary_curvature_limit(twist, material)
    twist_deg = np.array([0.0, 90.0, 200.0, 300.0, 340.0])
    kappa = np.interp(np.radians(twist_deg), twist, critical)
    fig = plots.plot_phase_diagram(twist_deg, kappa, [4.1, 3.6, 3.0, 2.1, 2.0], kappa_err=0.1 * kappa,
                                   critical_line=(np.degrees(twist), critical),
                                   binary_line=(np.degrees(twist), line), figsize=(4.0, 3.0), dpi=50)
    ax = fig.axes[0]
    shaded = ax.collections[0].get_paths()[0].vertices
    assert shaded[:, 1].max() <= np.nanmax(np.minimum(line, critical)) + 1e-9  # below both curves
    assert png_shape(plots.save_figure(fig, tmp_path / "phase.png")[0]) == (150, 200)

    speed = np.geomspace(1e-3, 0.5, 6)
    lam = theory.quench_fragment_length(speed)
    number = theory.quench_fragment_number(speed, 2.5)
    fig = plots.plot_quench_scaling(speed, lam, number, length_err=0.1 * lam, number_err=0.2 * number,
                                    length_fit=(speed, lam), number_fit=(speed, number),
                                    figsize=(6.0, 3.0), dpi=50)
    left, right = fig.axes
    assert left.get_xscale() == "log" and left.get_yscale() == "log"
    labels = [t.get_text() for t in left.get_legend().get_texts()]
    assert any("-0.25" in label for label in labels)
    assert any("0.25" in t.get_text() for t in right.get_legend().get_texts())
    assert png_shape(plots.save_figure(fig, tmp_path / "quench.png")[0]) == (150, 300)
    with pytest.raises(ParameterError, match="fragment_number"):
        plots.plot_quench_scaling(speed, lam, number[:3])


def test_power_law_exponent():
    v = np.geomspace(1e-3, 1.0, 7)
    assert plots.power_law_exponent(v, 3.0 * v ** -0.25) == pytest.approx(-0.25)


# --- movies ------------------------------------------------------------------------------

def test_gif_movie_frames(cascade, tmp_path):
    path = movie.write_movie(cascade, tmp_path / "cascade.gif", frames=4, fps=10, dpi=40,
                             figsize=(4.0, 3.0))
    images = imageio.mimread(path)
    assert len(images) == 4 and images[0].shape[:2] == (120, 160) == movie.frame_shape((4.0, 3.0), 40)
    with Image.open(path) as gif:
        assert gif.info["duration"] == 100  # ms per frame at 10 fps
    assert not np.array_equal(images[0], images[-1])
    assert only_files(tmp_path) == ["cascade.gif"]


def test_mp4_movie_frames_padded_to_even(binary, tmp_path):
    figsize = (4.025, 3.0)  # 161 px wide at 40 dpi: padded to 162
    path = movie.write_movie(binary, tmp_path / "binary.mp4", frames=6, dpi=40, figsize=figsize)
    with imageio.get_reader(path, format="FFMPEG") as reader:
        frames = [frame for frame in reader]
        assert reader.get_meta_data()["fps"] == pytest.approx(20.0)
    assert len(frames) == 6
    assert frames[0].shape == movie.frame_shape(figsize, 40) + (3,) == (120, 162, 3)
    assert only_files(tmp_path) == ["binary.mp4"]


def test_movie_view_is_fixed_and_holds_every_frame(cascade):
    scene = movie.movie_scene(cascade, frames=5, dpi=30, figsize=(4.0, 3.0))
    limits = []
    for frame in range(5):
        image = scene.draw(frame)
        assert image.shape == (90, 120, 3)
        limits.append((scene.ax.get_xlim(), scene.ax.get_ylim()))
        (x0, x1), (y0, y1) = limits[-1]
        xy = np.concatenate(scene.drawn[frame].pieces)
        assert np.all((xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1))
    assert all(lim == limits[0] for lim in limits)
    # pieces drawn = 1 + the cracks whose event time is at or before the frame's sample time
    frame_times = cascade.times[scene.index]
    expected = [1 + sum(e.time <= t for e in cascade.events) for t in frame_times]
    assert expected[0] < expected[-1] == cascade.n_fragments  # the frames span the cascade
    assert [len(d.pieces) for d in scene.drawn] == expected
    assert scene.stamp.get_text() == f"t = {cascade.times[-1] * 1e3:6.3f} ms\n{cascade.n_fragments} pieces"


def test_failing_movie_keeps_the_old_file(cascade, tmp_path, monkeypatch):
    target = tmp_path / "old.gif"
    target.write_bytes(b"old movie")
    calls = []

    def broken(tube, drawn):
        calls.append(1)
        if len(calls) > 2:
            raise RuntimeError("frame 3 failed")

    monkeypatch.setattr(movie, "update_tube", broken)
    with pytest.raises(RuntimeError, match="frame 3"):
        movie.write_movie(cascade, target, frames=5, dpi=20, figsize=(4.0, 3.0))
    assert target.read_bytes() == b"old movie"
    assert only_files(tmp_path) == ["old.gif"]


def test_movie_arguments_are_checked(cascade, tmp_path):
    with pytest.raises(ParameterError, match="movie path"):
        movie.write_movie(cascade, tmp_path / "x.avi")
    with pytest.raises(ParameterError, match="fps"):
        movie.write_movie(cascade, tmp_path / "x.gif", fps=0)
    with pytest.raises(ParameterError, match="frames"):
        movie.write_movie(cascade, tmp_path / "x.gif", frames=10_000)
    assert only_files(tmp_path) == []
