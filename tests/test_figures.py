"""Figures read without asking: nothing drawn over the data, labelled criteria, the Fig. 1f curves,
quench movies and concise reprs (checked in display coordinates or on the drawn data)."""

import imageio.v2 as imageio
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.transforms import Bbox
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

import rodbreak as rb
from rodbreak.studies import analysis
from rodbreak.output import movie, plots
from rodbreak.model import theory
from rodbreak.output.plots import plot_critical_ellipse
from rodbreak.solvers.statics import equilibrium


@pytest.fixture(scope="module", params=[0, 180, 360])
def twisted_cascade(request):
    """A replayed cascade at 0, 180 or 360 deg of twist, paper model at its 50 elements."""
    return rb.replay(rb.spaghetti(), 0.18, np.radians(request.param), min_fragment_length=0.03,
                     n_elements=50, fracture_model="paper")


@pytest.fixture(scope="module")
def quench():
    """A quench at 0.3 m/s, paper model at 50 elements, a tenth of a bending period of dynamic loading."""
    return rb.Quench(rb.spaghetti(), speed=0.3, n_elements=50, fracture_model="paper", lead_periods=0.1).run()


def drawn(fig):
    """Draw fig; its renderer."""
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def tube_extent(ax, tube: LineCollection) -> Bbox:
    """Display bbox of a tube: its segments' vertices padded by half its line width."""
    points = ax.transData.transform(np.concatenate(tube.get_segments()))
    pad = 0.5 * float(np.max(tube.get_linewidths())) * ax.figure.dpi / 72.0
    return Bbox.from_extents(*(points.min(axis=0) - pad), *(points.max(axis=0) + pad))


def inside(inner: Bbox, outer: Bbox) -> bool:
    return inner.x0 >= outer.x0 and inner.y0 >= outer.y0 and inner.x1 <= outer.x1 and inner.y1 <= outer.y1


# --- cascade snapshots ------------------------------------------------------------------

def test_snapshot_labels_and_scale_bar_clear_the_rods(twisted_cascade):
    fig = plots.plot_cascade_snapshots(twisted_cascade, dpi=60)
    renderer = drawn(fig)
    ax = fig.axes[0]
    tubes = [tube_extent(ax, c) for c in ax.collections if isinstance(c, LineCollection)]
    labels = [t.get_window_extent(renderer) for t in ax.texts]
    (bar,) = [a for a in ax.get_children() if isinstance(a, AnchoredSizeBar)]
    bar_box = bar.get_window_extent(renderer)
    assert len(tubes) == len(labels) >= 1
    assert all(t.get_text().startswith("t = ") for t in ax.texts)
    for box in labels + [bar_box]:
        assert inside(box, fig.bbox)  # nothing cut off at the figure's edges
        assert not any(box.overlaps(tube) for tube in tubes)
    for label, tube in zip(labels, tubes):  # each label level with its own row, left of it
        assert tube.y0 < 0.5 * (label.y0 + label.y1) < tube.y1 and label.x1 < tube.x0
    assert bar_box.y1 < min(tube.y0 for tube in tubes)  # under the last row


def test_default_snapshots_show_each_sample_once(twisted_cascade):
    fig = plots.plot_cascade_snapshots(twisted_cascade, dpi=20)
    shown = [t.get_text() for t in fig.axes[0].texts]
    assert len(shown) == min(5, len(np.unique(np.round(twisted_cascade.times, 9))))


# --- phase diagram ------------------------------------------------------------------------

def test_phase_diagram_legend_covers_no_point_and_agreement_is_explained():
    material = rb.spaghetti()
    twist = np.linspace(0.0, theory.yield_twist(material), 50)
    critical = theory.critical_curve(twist, material)
    line = theory.binary_curvature_limit(twist, material)
    # points everywhere, the upper right corner (where the legend used to be) included
    twist_deg = np.array([0.0, 90.0, 200.0, 300.0, 340.0, 330.0, 350.0, 300.0, 250.0])
    kappa = np.array([14.3, 13.8, 11.9, 8.0, 4.8, 13.5, 12.8, 14.6, 15.5])
    n = np.array([4.1, 3.6, 3.0, 2.1, 2.0, 3.3, 3.1, 3.5, 3.9])
    fig = plots.plot_phase_diagram(twist_deg, kappa, n, critical_line=(np.degrees(twist), critical),
                                   binary_line=(np.degrees(twist), line), theory_agreement=0.8,
                                   figsize=(4.0, 3.0), dpi=50)
    renderer = drawn(fig)
    ax = fig.axes[0]
    (legend,) = fig.legends + ([ax.get_legend()] if ax.get_legend() else [])
    box = legend.get_window_extent(renderer)
    assert {t.get_text() for t in legend.get_texts()} == {"binary fracture predicted", "binary limit (Eq. 7)",
                                                          "critical curve (Eq. 3)"}
    points = ax.transData.transform(np.column_stack([twist_deg, kappa]))
    assert not np.any((points[:, 0] >= box.x0) & (points[:, 0] <= box.x1)
                      & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1))
    assert not box.overlaps(ax.bbox) and inside(box, fig.bbox)  # off the axes, curves included
    title = ax.title
    assert "theory agreement 0.80" in title.get_text() and "Eq. 7" in title.get_text()
    assert inside(title.get_window_extent(renderer), fig.bbox)


# --- equilibrium ----------------------------------------------------------------------------

@pytest.mark.parametrize("criterion, meaning", [("paper", "paper criterion, Eq. 2"),
                                                ("von_mises", "von Mises stress σ [MPa]\n(cross-section, Eq. 4)")])
def test_equilibrium_stress_axis_names_the_criterion(criterion, meaning):
    eq = equilibrium(rb.spaghetti(), 0.2, 3.0, n_elements=20, criterion=criterion)
    fig = plots.plot_equilibrium(eq, figsize=(5.0, 6.0), dpi=40)
    renderer = drawn(fig)
    (stress_axes,) = [a for a in fig.axes if "MPa" in a.get_ylabel() and "arc length" in a.get_xlabel()]
    label = stress_axes.get_ylabel()
    assert meaning in label and "(paper)" not in label
    assert inside(stress_axes.yaxis.label.get_window_extent(renderer), fig.bbox)


# --- critical ellipse (Fig. 1f) ------------------------------------------------------------

def curve(fig, prefix):
    """(x, y) data of the line whose label starts with prefix."""
    (line,) = [ln for ln in fig.axes[0].lines if ln.get_label().startswith(prefix)]
    return np.asarray(line.get_xdata()), np.asarray(line.get_ydata())


def test_critical_ellipse_draws_the_three_criteria_in_closed_form():
    mat = rb.spaghetti()
    E, mu, r = mat.youngs_modulus, mat.shear_modulus, mat.radius
    sigma = {"paper": 1.9e7, "von_mises": 1.9e7, "principal": 5.3e7}
    tau = np.radians([0.0, 100.0, 200.0, 300.0]) / mat.length
    kappa = np.array([14.0, 13.5, 11.8, 8.2])
    fig = plot_critical_ellipse(tau, kappa, material=mat, sigma_c=sigma, curvature_err=0.5, dpi=40)
    x, y = curve(fig, "Eq. 5")
    s = sigma["principal"]
    np.testing.assert_allclose(y, (s ** 2 / r ** 2 - mu ** 2 * x ** 2) * r / (np.sqrt(2.0) * E * s),
                               rtol=1e-9, atol=1e-9)
    printed = np.sqrt(mu ** 2 * r ** 2 * x ** 2 + E ** 2 * r ** 2 * y ** 2
                      + E * r ** 2 * y * np.sqrt(E ** 2 * y ** 2 + 2 * mu ** 2 * x ** 2))
    np.testing.assert_allclose(printed, s, rtol=1e-9)  # every point of the curve on Eq. 5
    assert x[-1] == pytest.approx(s / (mu * r)) and y[0] == pytest.approx(s / (np.sqrt(2.0) * E * r))
    for prefix, name, factor in (("Eq. 3", "paper", 0.5), ("Eq. 4", "von_mises", 0.75)):
        x, y = curve(fig, prefix)
        np.testing.assert_allclose(E ** 2 * r ** 2 * y ** 2 / 4 + factor * mu ** 2 * r ** 2 * x ** 2,
                                   sigma[name] ** 2, rtol=1e-9)
    (points,) = [c for c in fig.axes[0].containers if c.get_label() == "first fractures"]
    np.testing.assert_allclose(points.lines[0].get_xdata(), tau)
    np.testing.assert_allclose(points.lines[0].get_ydata(), kappa)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(t.startswith("Eq. 5") and "53 MPa" in t for t in labels)


def test_critical_ellipse_fits_each_criterion_and_keeps_the_legend_off_the_data():
    mat = rb.spaghetti()
    twist = np.radians([0.0, 60.0, 120.0, 180.0, 240.0, 300.0])
    kappa = theory.critical_curve(twist, mat, 1.9e7)
    fig = plot_critical_ellipse(twist / mat.length, kappa, material=mat, dpi=40)
    renderer = drawn(fig)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(t.startswith("Eq. 3") and "σ_c = 19 MPa" in t for t in labels)  # fitted: recovers the input
    principal = analysis.fit_critical_stress(twist, kappa, mat, criterion="principal").sigma_c
    assert any(t.startswith("Eq. 5") and f"σ_c = {principal / 1e6:.3g} MPa" in t for t in labels)
    x, y = curve(fig, "Eq. 5")  # drawn at its own fitted sigma_c^P
    assert y[0] == pytest.approx(principal / (np.sqrt(2.0) * mat.youngs_modulus * mat.radius))
    assert not fig.legends[0].get_window_extent(renderer).overlaps(fig.axes[0].bbox)
    # a point not measured (an empty sector: NaN) is left out, a NaN error drawn as none
    fig = plot_critical_ellipse(np.append(twist, np.nan) / mat.length, np.append(kappa, np.nan), material=mat,
                                sigma_c=1.9e7, curvature_err=np.append(np.full(5, 0.1), [np.nan, np.nan]), dpi=40)
    (points,) = fig.axes[0].containers
    np.testing.assert_allclose(points.lines[0].get_xdata(), twist / mat.length)


# --- quench movie ----------------------------------------------------------------------------

def test_quench_movie_frames(quench, tmp_path):
    index = movie.default_frames(quench)
    assert len(quench.times) > movie.MAX_FRAMES >= index.size
    assert np.all(np.diff(index) > 0)
    first = np.searchsorted(quench.times, quench.events[0].time) - 1
    last_event = quench.events[-1].time
    cascade = np.flatnonzero((quench.times > quench.times[first] - 1e-12) & (quench.times <= last_event))
    assert np.isin(cascade, index).all()  # every sample of the cascade is a frame
    scene = movie.movie_scene(quench, dpi=20, figsize=(4.0, 3.0))
    assert np.array_equal(scene.index, index)
    assert scene.notes[0] == f"D = {quench.settings['switch_end_distance'] * 100:5.2f} cm"
    assert len(scene.drawn[0].pieces) == 1 and len(scene.drawn[-1].pieces) == quench.n_fragments

    frames = movie.default_frames(quench, max_frames=12)
    path = movie.write_movie(quench, tmp_path / "q.mp4", frames=frames, dpi=40, figsize=(4.0, 3.0))
    with imageio.get_reader(path, format="FFMPEG") as reader:
        images = [frame for frame in reader]
    assert len(images) == frames.size == 12
    assert images[0].shape == movie.frame_shape((4.0, 3.0), 40) + (3,)
    assert not np.array_equal(images[0], images[-1])


# --- reprs -------------------------------------------------------------------------------------

def check_repr(obj, *needles):
    text = repr(obj)
    assert len(text) < 300 and "array(" not in text and "\n" not in text, text
    for needle in needles:
        assert needle in text, (needle, text)
    return text


def test_cascade_and_quench_reprs(twisted_cascade, quench):
    for result in (twisted_cascade, quench):
        lengths = [f"{x:.3f}" for x in result.fragment_lengths]
        check_repr(result, f"CascadeResult({result.n_fragments} fragments [", lengths[0], lengths[-1],
                   f"sigma_c = {result.sigma_c / 1e6:.3g} MPa", "50 elements", "dt = 1 us",
                   f"{len(result.events)} crack", f"{len(result.times)} samples")
        check_repr(result.history(), f"History({len(result.times)} samples")
        check_repr(result.final, f"{result.final.n_vertices} vertices", f"{result.n_fragments} pieces")
    check_repr(quench, "quench v = 300 mm/s", f"{quench.events[0].time * 1e3:.3f}")


def test_equilibrium_rod_and_release_reprs():
    eq = equilibrium(rb.spaghetti(), 0.2, 3.0, n_elements=20)
    check_repr(eq, "Equilibrium(D = 20 cm", f"{eq.peak_stress / 1e6:.3g} MPa", "21 vertices",
               f"kappa_max = {eq.kappa_max:.3g} 1/m")
    check_repr(eq.rod, "Rod(spaghetti", "21 vertices", "20 elements in 1 piece", "end to end 20 cm")
    release = rb.Release(rb.spaghetti(), 0.2, duration=5e-5, n_elements=20).run()
    check_repr(release, f"cut at s = {release.position * 100:.2f} cm",
               f"kappa0 = {release.initial_curvature:.4g} 1/m", "20 elements")
    check_repr(release.dynamics, f"DynamicsResult({release.dynamics.n_samples} samples",
               "dt = ", f"{release.dynamics.n_steps} steps", "2 pieces")
