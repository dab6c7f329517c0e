"""Quick start: a bent, twisted spaghetti rod held on rotary stages rings for 2 ms.

    python examples/quickstart.py
"""

import numpy as np

import rodbreak as rb

material = rb.spaghetti()
n = 50
s_mid = (np.arange(n) + 0.5) * material.length / n  # arc length at the edge midpoints
twist = np.radians(270)
# a bow of tangent angle 0.3 cos(pi s / L), edges at rest length, uniform twist density Tw / L
rod = rb.Rod.from_tangent_angles(material, 0.3 * np.cos(np.pi * s_mid / material.length),
                                 twist=twist * s_mid / material.length)
boundary = (rb.Hinged("start", twist_angle=0.0), rb.Hinged("end", twist_angle=twist))
result = rb.simulate(rod, boundary, duration=2e-3, dt=1e-6, sample_interval=2e-4)

print(f"material: {material.name}, L = {material.length * 100:g} cm, 2r = {2e3 * material.radius:g} mm")
print(f"twist wave speed {material.twist_wave_speed:.0f} m/s, stable dt {rb.stable_time_step(rod) * 1e6:.2f} us")
print(f"{'t [ms]':>8} {'kinetic [mJ]':>13} {'bend [mJ]':>10} {'twist [mJ]':>11} {'max kappa [1/m]':>16} {'total [mJ]':>11}")
for k, t in enumerate(result.times):
    print(f"{t * 1e3:8.2f} {result.energy('kinetic')[k] * 1e3:13.4f} {result.energy('bend')[k] * 1e3:10.4f}"
          f" {result.energy('twist')[k] * 1e3:11.4f} {result.curvature[k].max():16.3f}"
          f" {result.total_energy[k] * 1e3:11.5f}")
