# ---
# jupyter:
#   jupytext:
#     formats: py:percent,ipynb
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A tour of rodbreak
#
# Dry spaghetti bent by its ends breaks into three or more pieces (Feynman's observation):
# the first crack releases a flexural wave that overloads the rod elsewhere. Twisted first,
# the rod breaks in two (Heisser, Patil, Stoop & Dunkel, "Controlling fracture cascades
# through twisting and quenching"). This notebook replays one cascade, maps fragment number
# over twist and critical curvature, and draws a movie frame. Every quantity is SI.
#
# The cascades below use the paper's own simulation (`fracture_model="paper"`, 50 elements),
# which takes well under a second each; the default `dynamic` model converges with the mesh
# and is the one to use for results.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import rodbreak as rb
from rodbreak.model import theory
from rodbreak.output.movie import render_frames
from rodbreak.output.plots import plot_cascade_snapshots, plot_phase_diagram

material = rb.spaghetti()  # the paper's constants
print(f"{material.name}: L = {material.length * 100:g} cm, r = {material.radius * 1e3:g} mm, "
      f"E = {material.youngs_modulus / 1e9:g} GPa, sigma_c = {material.critical_stress / 1e6:g} MPa")

# %% [markdown]
# ## One cascade
#
# Replay an experiment: an untwisted rod that broke when its ends were D = 18 cm apart.
# The equilibrium at D is on the point of fracture; the first crack starts the cascade and no
# crack may leave a piece shorter than the minimum fragment length lambda = 3.6 cm.

# %%
result = rb.replay(material, 0.18, 0.0, min_fragment_length=0.036, fracture_model="paper",
                   n_elements=50)
print(repr(result))
for event in sorted(result.events, key=lambda e: e.time):
    print(f"crack at s = {event.position * 100:5.2f} cm, t = {event.time * 1e3:.3f} ms")

# %% [markdown]
# The rod at a few times from the first crack on, coloured by the effective stress; the
# fragments are slid apart at open cracks (circled) so that the cracks show.

# %%
snapshots = plot_cascade_snapshots(result)
snapshots

# %% [markdown]
# ## A small phase diagram
#
# The paper's Fig. 1e: fragment number over twist Tw and critical curvature kappa_c. Each
# point replays a rod twisted by Tw that broke at end distance D (a smaller D means a larger
# kappa_c). Below the dashed Eq. 7 line the rod is predicted to break in two; C, the
# curvature overshoot after the first crack, is measured in the same runs.

# %%
rows = []
for twist_deg in (0, 100, 200, 300):
    for end_distance in (0.17, 0.20, 0.23):  # [m]
        point = rb.replay(material, end_distance, np.radians(twist_deg), min_fragment_length=0.03,
                          fracture_model="paper", n_elements=50)
        rows.append({"twist_deg": twist_deg, "end_distance_m": end_distance,
                     "kappa_c_per_m": point.kappa_c, "n_fragments": point.n_fragments, "C": point.C})
table = pd.DataFrame(rows)
C = float(table["C"].mean())
print(table.round(3).to_string(index=False))
print(f"C = {C:.3f} (paper: 1.5); binary fracture expected above "
      f"{np.degrees(theory.binary_onset_twist(material, C=C)):.0f} deg of twist")

# %%
line = np.linspace(0.0, theory.yield_twist(material) * (1 - 1e-9), 200)
phase = plot_phase_diagram(table["twist_deg"], table["kappa_c_per_m"], table["n_fragments"],
                           critical_line=(np.degrees(line), theory.critical_curve(line, material)),
                           binary_line=(np.degrees(line), theory.binary_curvature_limit(line, material, C)))
phase

# %% [markdown]
# ## A movie frame
#
# `rodbreak.output.movie.write_movie(result, "cascade.mp4")` writes the whole cascade (MP4 or GIF);
# `render_frames` gives its frames as RGB arrays. Here the frame just after the second crack.

# %%
second = sorted(e.time for e in result.events)[1]
index = int(np.searchsorted(result.times, second))
frame = next(render_frames(result, [min(index + 1, len(result.times) - 1)]))
fig, ax = plt.subplots(figsize=(8, 4.5))
ax.imshow(frame)
ax.set_axis_off()
plt.show()
