"""Calibration: material constants from bench measurements, then measured trials mapped to kappa_c.

    python examples/calibrate_bench.py
"""

from pathlib import Path

from rodbreak.studies import calibrate as cal

data = Path(__file__).parent / "data"
radius = cal.radius_from_csv(data / "calipers.csv")
density = cal.density_from_csv(data / "weighing.csv", radius.value, radius.stderr)
youngs = cal.buckling_from_csv(data / "buckling.csv", radius.value, radius.stderr)
shear = cal.pendulum_from_csv(data / "pendulum.csv", 2.0e-6, radius.value, 0.05e-6, radius.stderr)
calibration = cal.calibrate_material(0.24, radius, density, youngs, shear_modulus=shear,
                                     critical_stress=1.9e7, min_fragment_length=0.03)
for name, estimate in calibration.estimates.items():
    print(f"{name:>18}: {estimate}")
trials = cal.import_trials(data / "trials.csv", calibration.material)
print(trials.to_string(index=False))
