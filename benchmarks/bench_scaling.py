"""Cost against mesh size: per step and per experiment point, N = 50 ... 800 elements.

    python benchmarks/bench_scaling.py [--json] [--figure docs/scaling.png]

us_per_step: one Verlet step of a bent, twisted spaghetti rod (bench_dynamics' rod) [us];
dt_s: the default step at that mesh (0.8 of the stability limit, at most 1 us);
point_s: one replay point at D = 18 cm, Tw = 0 (loaded equilibrium, the dynamic-model cascade
with lambda = 3.6 cm, and C) [s]; per_step_per_element_ns for the linear part.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from bench_dynamics import bent_twisted_rod  # noqa: E402

MESHES = (50, 100, 200, 400, 800)


def step_cost(n_elements: int, repeats: int) -> tuple[float, float]:
    """(median wall time of one step [us], dt [s]) for the rod of n_elements."""
    import rodbreak as rb
    from rodbreak.model.fracture import fracture_model
    from rodbreak.rods.der.resolution import auto_time_step

    rod, boundary = bent_twisted_rod(n_elements)
    dt = auto_time_step(rod.material, n_elements, fracture_model(None))
    n_steps = max(2000, 400_000 // n_elements)
    rb.simulate(rod, boundary, n_steps=10, dt=dt)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        rb.simulate(rod, boundary, n_steps=n_steps, dt=dt, sample_interval=100 * dt)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) / n_steps * 1e6, dt


def point_cost(n_elements: int, repeats: int) -> float:
    """Median wall time [s] of one replay point at n_elements."""
    import rodbreak as rb
    from rodbreak.rods.der.resolution import ResolutionWarning

    mat = rb.spaghetti()

    def point():
        with warnings.catch_warnings():   # the coarse meshes are under-resolved on purpose
            warnings.simplefilter("ignore", ResolutionWarning)
            return rb.replay(mat, 0.18, 0.0, min_fragment_length=0.036, n_elements=n_elements)

    point()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        point()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def figure(report: dict, path: Path) -> None:
    """Log-log plot of the step and point costs against N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array(report["n_elements"], dtype=float)
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.6), dpi=120)
    left.loglog(n, report["us_per_step"], "o-", label="measured")
    left.loglog(n, report["us_per_step"][0] * n / n[0], "k:", label="~ N")
    left.set(xlabel="elements N", ylabel="one step [us]", title="per step")
    right.loglog(n, report["point_s"], "s-", color="C1", label="measured")
    right.loglog(n, report["point_s"][-1] * (n / n[-1]) ** 3, "k:",
                 label="~ N^3 (dt ~ h^2: bending-limited)")
    right.set(xlabel="elements N", ylabel="one replay point [s]", title="per point (cascade + C)")
    left.legend(frameon=False)
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xticks(n, [str(int(v)) for v in n])
        ax.minorticks_off()
    ticks = [t for t in (1, 2, 3, 5, 10, 20, 30, 50, 100, 200)
             if min(report["us_per_step"]) / 1.5 <= t <= max(report["us_per_step"]) * 1.5]
    left.set_yticks(ticks, [str(t) for t in ticks])
    right.legend(frameon=False, loc="upper left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--figure", type=Path, default=None, help="write the figure here (PNG)")
    parser.add_argument("--from-json", type=Path, default=None,
                        help="draw the figure from a report this script printed before")
    args = parser.parse_args()
    if args.from_json is not None:
        figure(json.loads(args.from_json.read_text()), args.figure or Path("scaling.png"))
        return
    report = {"n_elements": list(MESHES), "us_per_step": [], "dt_s": [], "point_s": []}
    for n in MESHES:
        us, dt = step_cost(n, args.repeats)
        report["us_per_step"].append(us)
        report["dt_s"].append(dt)
        report["point_s"].append(point_cost(n, max(1, args.repeats - 1)))
    report["per_step_per_element_ns"] = [1e3 * us / n for us, n in zip(report["us_per_step"], MESHES)]
    if args.figure is not None:
        figure(report, args.figure)
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>24}: {value}")


if __name__ == "__main__":
    main()
