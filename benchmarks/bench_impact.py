"""Speed of one axial impact run at the resolution rodbreak chooses for it.

    python benchmarks/bench_impact.py [--json] [--speed 30] [--min-fragment-length 0.002]

One struck spaghetti rod (dynamic fracture model, automatic mesh: the cascade's rule for lambda
and 10 edges per buckling wavelength) for its default duration; reports the mesh, the step, the
number of steps, the wall time and the fragments.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--speed", type=float, default=30.0, help="impact speed [m/s]")
    parser.add_argument("--min-fragment-length", type=float, default=0.002, help="lambda [m]")
    args = parser.parse_args()
    import rodbreak as rb
    from rodbreak.experiments.impact import Impact, impact_summary

    mat = rb.spaghetti()
    Impact(mat, args.speed, duration=1e-5, n_elements=50).run()  # compile / load the cache (a crack opens in 3 us)
    t0 = time.perf_counter()
    result = Impact(mat, args.speed, seed=1, min_fragment_length=args.min_fragment_length).run()
    wall = time.perf_counter() - t0
    summary = impact_summary(result)
    report = {"speed_m_s": args.speed, "min_fragment_length_m": args.min_fragment_length,
              "n_elements": summary["n_elements"], "dt_s": summary["dt_s"],
              "duration_s": float(result.settings.duration),
              "steps": int(round(result.settings.duration / result.settings.dt)), "wall_s": wall,
              "us_per_step": wall / (result.settings.duration / result.settings.dt) * 1e6,
              "n_fragments": summary["n_fragments"],
              "mean_fragment_length_m": summary["mean_fragment_length_m"]}
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>24}: {value}")


if __name__ == "__main__":
    main()
