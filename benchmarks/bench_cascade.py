"""Speed of one complete fracture cascade (replay at D = 18 cm, lambda = 3.6 cm, 2 ms).

    python benchmarks/bench_cascade.py [--json] [--repeats 9]

cascade_s: run_cascade from the loaded equilibrium with the paper's model and mesh (50
elements, dt = 1 us; first, compiling run excluded); cascade_with_C_s: the same plus the
companion run that gives C; events_per_run for context.
auto_n_elements, auto_dt_s: the converged resolution the dynamic model chooses by default;
cascade_auto_s: one cascade there (dynamic model, from the loaded equilibrium), at Tw = 0 and
360 deg; auto_over_paper: its cost over the paper-mesh cascade (the cost of convergence).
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    import rodbreak as rb
    from rodbreak.cascade import run_cascade
    from rodbreak.resolution import resolve
    from rodbreak.statics import equilibrium, loaded_equilibrium

    material = rb.spaghetti()
    auto = resolve(material, 0.036)
    report = {"cascade_s": {}, "cascade_with_C_s": {}, "fragments": {}, "events_per_run": {},
              "auto_n_elements": auto.n_elements, "auto_dt_s": auto.dt, "cascade_auto_s": {},
              "fragments_auto": {}, "auto_over_paper": {}}
    for key, twist_deg in (("tw0", 0.0), ("tw360", 360.0)):
        eq = equilibrium(material, 0.18, np.radians(twist_deg), n_elements=50)

        def cascade():
            return run_cascade(eq.rod, eq.boundary, "replay", 0.036, duration=2e-3, dt=1e-6,
                               stop_when_done=False, fracture_model="paper")

        report["cascade_s"][key] = median_time(cascade, args.repeats)
        report["cascade_with_C_s"][key] = median_time(lambda: cascade().C, args.repeats)
        result = cascade()
        report["fragments"][key] = result.n_fragments
        report["events_per_run"][key] = len(result.events)
        fine = loaded_equilibrium(material, 0.18, np.radians(twist_deg), n_elements=auto.n_elements)

        def cascade_auto():
            return run_cascade(fine.rod, fine.boundary, "replay", 0.036, duration=2e-3, dt=auto.dt,
                               stop_when_done=False)

        report["cascade_auto_s"][key] = median_time(cascade_auto, max(1, args.repeats // 3))
        report["fragments_auto"][key] = cascade_auto().n_fragments
        report["auto_over_paper"][key] = report["cascade_auto_s"][key] / report["cascade_s"][key]
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>18}: {value}")


if __name__ == "__main__":
    main()
