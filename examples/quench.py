"""Quenching: bending faster shortens the minimum fragment length, lambda ~ v^(-1/4), and the rod
breaks into more pieces (paper Fig. 2).

    python examples/quench.py
"""

import rodbreak as rb

material = rb.spaghetti()
for speed in (1e-3, 3e-2, 0.5):  # m/s
    result = rb.Quench(material, speed, cascade={"strength_disorder": 0.02, "seed": 1}).run()
    print(f"v = {speed * 1e3:6.1f} mm/s: lambda = {result.min_fragment_length * 100:.2f} cm, "
          f"{result.n_fragments} pieces, smallest {result.fragment_lengths.min() * 100:.2f} cm, "
          f"kinetic/elastic energy density {result.settings['kinetic_to_elastic']:.1e}")
