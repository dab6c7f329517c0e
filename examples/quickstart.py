"""Quick start: Feynman's observation and how twist beats it.

A spaghetti rod bent until it breaks at zero twist shatters into more than two pieces; twisted
by 300 degrees first, it breaks in two.

    python examples/quickstart.py
"""

import numpy as np

import rodbreak as rb

material = rb.spaghetti()  # L = 24 cm, 2r = 1.4 mm, E = 3.8 GPa, nu = 0.3, sigma_c = 19 MPa
print(f"{material.name}: L = {material.length * 100:g} cm, c_theta = {material.twist_wave_speed:.0f} m/s, "
      f"sigma_c = {material.critical_stress / 1e6:g} MPa")

for twist_deg in (0, 180, 300):
    # twist on the rotary stages, bend quasi-statically until the stress reaches sigma_c, cascade
    result = rb.predict(material, np.radians(twist_deg), min_fragment_length=0.03)
    d = result.settings["end_distance"]
    times = ", ".join(f"{e.time * 1e3:.3f}" for e in result.events)
    print(f"twist {twist_deg:3d} deg: breaks at D = {d * 100:.2f} cm (kappa_c = {result.kappa_c:.2f} 1/m) "
          f"into {result.n_fragments} pieces; cracks at t = {times} ms; C = {result.C:.2f} "
          f"({result.settings['n_elements']} elements, dt = {result.settings['dt_s'] * 1e9:.0f} ns)")
