"""Figures with matplotlib (Agg canvas, no screen); every plot function returns a Figure.

plot_cascade_snapshots (paper Figs. 1b,d and 3a), plot_cascade_history (energies and stress
against time), plot_equilibrium (shape, curvature and stress profile), plot_phase_diagram
(Fig. 1e), plot_critical_ellipse (Fig. 1f: kappa_c against twist density with the Eq. 3, 4 and 5
curves), plot_quench_scaling (Fig. 2d,e), plot_release (the overshoot against the similarity
solution), plot_impact_scaling (fragment length against impact speed); save_figure writes PNG and/or PDF atomically.
Inputs are SI; axes show convenient units (ms, cm, MPa, mm/s), named in the labels.
Rods are drawn as tubes: thick lines whose width is the rod diameter times radius_scale, as
the paper enlarges its rods; fragments are slid apart by `gap` [m] along the rod at open cracks so that
cracks show ("gaps between fragments enhanced for visualization", Fig. 3).

Modules: drawing (figures, saving, tubes, colours: what every figure shares), cascades,
equilibrium, ellipse, sweeps, release, impact.
"""

from .cascades import default_snapshot_times, fragment_caption, plot_cascade_history, plot_cascade_snapshots
from .drawing import (FIGURE_SUFFIXES, GAP, RADIUS_SCALE, SCALE_BAR_LENGTH, STRESS_CMAP, DrawnRod, Plane,
                      add_scale_bar, add_stress_colorbar, add_tube, bending_plane, cell_edges,
                      crack_marker_size, criterion_label, critical_stress_of, default_gap, drawn_rod,
                      new_figure, points_per_metre, save_figure, stress_norm, tube_segments, tube_width,
                      update_tube)
from .ellipse import CRITERION_STYLES, critical_ellipse_curve, criterion_stresses, plot_critical_ellipse
from .equilibrium import plot_equilibrium
from .impact import plot_impact_scaling
from .release import plot_release
from .sweeps import agreement_caption, plot_phase_diagram, plot_quench_scaling, power_law_exponent

__all__ = ["default_snapshot_times", "fragment_caption", "plot_cascade_history",
           "plot_cascade_snapshots", "FIGURE_SUFFIXES", "GAP", "RADIUS_SCALE", "SCALE_BAR_LENGTH",
           "STRESS_CMAP", "DrawnRod", "Plane", "add_scale_bar", "add_stress_colorbar", "add_tube",
           "bending_plane", "cell_edges", "crack_marker_size", "critical_stress_of", "default_gap",
           "drawn_rod", "new_figure", "points_per_metre", "save_figure", "stress_norm",
           "tube_segments", "tube_width", "update_tube", "plot_equilibrium", "plot_phase_diagram",
           "plot_quench_scaling", "power_law_exponent", "criterion_label",
           "CRITERION_STYLES", "critical_ellipse_curve", "criterion_stresses", "plot_critical_ellipse",
           "agreement_caption", "plot_impact_scaling", "plot_release"]
