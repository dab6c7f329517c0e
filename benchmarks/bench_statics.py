"""Benchmark of the quasi-static solver: one equilibrium from a nearby shape, and a whole loading path.

Usage: python benchmarks/bench_statics.py [--json] [--repeat N]
Prints median wall times [s], the first (compiling) call excluded; --json prints one JSON object
{"equilibrium_s": {"tw0": ..., "tw270": ...}, "loading_path_s": ...}.
Targets: one equilibrium <= 20 ms, a loading path <= 200 ms (spaghetti, 50 elements).
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import rodbreak as rb  # noqa: E402
from rodbreak.solvers import statics  # noqa: E402

END_DISTANCE = 0.18       # m
NEARBY = 0.181            # m, the shape each timed equilibrium starts from
SIGMA_C = 19e6            # Pa
N_ELEMENTS = 50


def median_time(call, repeat: int) -> tuple[float, object]:
    """Median wall time [s] of call() over repeat runs after one untimed warm-up, and the last result."""
    result = call()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), result


def main() -> None:
    """Run the benchmark and print the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeat", type=int, default=20, help="timed runs per case")
    args = parser.parse_args()
    material = rb.spaghetti()
    equilibrium_s, details = {}, {}
    for key, degrees in (("tw0", 0.0), ("tw270", 270.0)):
        twist = math.radians(degrees)
        near = statics.equilibrium(material, NEARBY, twist, n_elements=N_ELEMENTS)
        seconds, eq = median_time(
            lambda: statics.equilibrium(material, END_DISTANCE, twist, initial=near), args.repeat)
        equilibrium_s[key] = seconds
        details[key] = eq
    path_s, path = median_time(
        lambda: statics.loading_path(material, 0.0, n_elements=N_ELEMENTS, stop_at_stress=SIGMA_C),
        max(3, args.repeat // 4))
    if args.json:
        print(json.dumps({"equilibrium_s": equilibrium_s, "loading_path_s": path_s}))
        return
    for key, eq in details.items():
        print(f"equilibrium {key}: {equilibrium_s[key] * 1e3:.2f} ms ({eq.iterations} iterations, "
              f"residual {eq.residual:.2g}, kappa_max {eq.kappa_max:.4f} 1/m)  target <= 20 ms")
    print(f"loading path Tw=0 to sigma_c = {SIGMA_C:g} Pa: {path_s * 1e3:.1f} ms "
          f"({len(path.equilibria)} steps, {int(path.iterations.sum())} iterations, fracture at "
          f"D = {path.fracture_end_distance * 1e2:.4f} cm)  target <= 200 ms")


if __name__ == "__main__":
    main()
