"""Speed of one complete fracture cascade (replay at D = 18 cm, lambda = 3.6 cm, 2 ms).

    python benchmarks/bench_cascade.py [--json] [--repeats 9]

cascade_s: run_cascade from the loaded equilibrium with the paper's model and mesh (50
elements, dt = 1 us; first, compiling run excluded; C not measured); cascade_with_C_s: the same
plus the companion run that gives C; events_per_run for context.
auto_n_elements, auto_dt_s: the converged resolution the dynamic model chooses by default;
cascade_auto_s: one cascade there (dynamic model, from the loaded equilibrium), at Tw = 0 and
360 deg; auto_over_paper: its cost over the paper-mesh cascade (the cost of convergence).
predict_point_s: a whole rb.predict point (loading path to sigma_c = 19 MPa, then the cascade
with C) at the default resolution, at Tw = 0 and 300 deg; predict_over_cascade: that over its
own cascade (run_cascade from the fracture equilibrium with the same settings);
predict_point_paper_s, predict_over_cascade_paper: the same with the paper's model at 50 elements.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def median_time(fn, repeats: int) -> float:
    """Median wall time [s] of fn() over repeats calls after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def predict_point(material, twist: float, model: dict, repeats: int) -> tuple[float, float]:
    """(median wall time [s] of a whole predict point, that over its own cascade's)."""
    import rodbreak as rb
    from rodbreak.solvers.cascade import run_cascade
    from rodbreak.rods.der.resolution import resolve
    from rodbreak.solvers.statics import fracture_end_distance

    res = resolve(material, 0.036, model.get("n_elements", "auto"), None, model.get("fracture_model"))
    _, eq = fracture_end_distance(material, None, twist, n_elements=res.n_elements)
    point = median_time(lambda: rb.predict(material, twist, min_fragment_length=0.036, **model), repeats)
    cascade = median_time(lambda: run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=res.dt,
                                              fracture_model=model.get("fracture_model")), repeats)
    return point, point / cascade


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    import rodbreak as rb
    from rodbreak.solvers.cascade import run_cascade
    from rodbreak.rods.der.resolution import resolve
    from rodbreak.solvers.statics import equilibrium, loaded_equilibrium

    material = rb.spaghetti()
    auto = resolve(material, 0.036)
    report = {"cascade_s": {}, "cascade_with_C_s": {}, "fragments": {}, "events_per_run": {},
              "auto_n_elements": auto.n_elements, "auto_dt_s": auto.dt, "cascade_auto_s": {},
              "fragments_auto": {}, "auto_over_paper": {}}
    for key, twist_deg in (("tw0", 0.0), ("tw360", 360.0)):
        eq = equilibrium(material, 0.18, np.radians(twist_deg), n_elements=50)

        def cascade():
            return run_cascade(eq.rod, eq.boundary, "replay", 0.036, duration=2e-3, dt=1e-6,
                               stop_when_done=False, fracture_model="paper", measure_C=False)

        def cascade_with_C():
            return run_cascade(eq.rod, eq.boundary, "replay", 0.036, duration=2e-3, dt=1e-6,
                               stop_when_done=False, fracture_model="paper", measure_C=True)

        report["cascade_s"][key] = median_time(cascade, args.repeats)
        report["cascade_with_C_s"][key] = median_time(cascade_with_C, args.repeats)
        result = cascade()
        report["fragments"][key] = result.n_fragments
        report["events_per_run"][key] = len(result.events)
        fine = loaded_equilibrium(material, 0.18, np.radians(twist_deg), n_elements=auto.n_elements)

        def cascade_auto():
            return run_cascade(fine.rod, fine.boundary, "replay", 0.036, duration=2e-3, dt=auto.dt,
                               stop_when_done=False, measure_C=False)

        report["cascade_auto_s"][key] = median_time(cascade_auto, max(1, args.repeats // 3))
        report["fragments_auto"][key] = cascade_auto().n_fragments
        report["auto_over_paper"][key] = report["cascade_auto_s"][key] / report["cascade_s"][key]
    for suffix, model in (("", {}), ("_paper", {"fracture_model": "paper", "n_elements": 50})):
        point, ratio = {}, {}
        for key, twist_deg in (("tw0", 0.0), ("tw300", 300.0)):
            point[key], ratio[key] = predict_point(material, np.radians(twist_deg), model,
                                                   max(1, args.repeats // 3))
        report[f"predict_point{suffix}_s"], report[f"predict_over_cascade{suffix}"] = point, ratio
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>18}: {value}")


if __name__ == "__main__":
    main()
