"""Does an impact's fragment size depend on the minimum fragment length lambda?

    python benchmarks/impact_lambda_study.py [--json] [--speeds 30,50,100] [--lambdas 1,2,4]
        [--seeds 2] [--elements 1200] [--weibull-modulus 5] [--incubation-time 10]

Struck 24 cm spaghetti rods (dynamic fracture model) on one mesh for every lambda, so that only
lambda changes: for each speed and lambda [mm], the fragment count, mean and median fragment
length, the share of fragments no longer than lambda (the pieces a crest shatters into) and the
buckling wavelength measured at the first crack, each averaged over the seeds. Where the lengths
do not move with lambda, lambda is below the fragments and they come from the dynamics.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402


def floats(text: str) -> list[float]:
    """A comma list of numbers."""
    return [float(x) for x in text.split(",") if x.strip()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--speeds", type=floats, default=[30.0, 50.0, 100.0], help="impact speeds [m/s]")
    parser.add_argument("--lambdas", type=floats, default=[1.0, 2.0, 4.0], help="minimum fragment lengths [mm]")
    parser.add_argument("--seeds", type=int, default=2, help="straightness errors (and strengths) per point")
    parser.add_argument("--elements", type=int, default=1200, help="rod elements, the same for every lambda")
    parser.add_argument("--weibull-modulus", type=float, default=None, help="Weibull joint strengths (default: uniform sigma_c)")
    parser.add_argument("--incubation-time", type=float, default=None, help="incubation time [us] (default: the model's 10 us)")
    args = parser.parse_args()
    import numpy as np

    import rodbreak as rb
    from rodbreak.model.fracture import FractureModel
    from rodbreak.experiments.impact import Impact, measured_buckling_wavelength

    mat = rb.spaghetti()
    model = FractureModel("dynamic", incubation_time=None if args.incubation_time is None else args.incubation_time * 1e-6)
    options = {} if args.weibull_modulus is None else {"weibull_modulus": args.weibull_modulus}
    rows = []
    t0 = time.perf_counter()
    for speed in args.speeds:
        for lam_mm in args.lambdas:
            lam = lam_mm * 1e-3
            runs = [Impact(mat, speed, min_fragment_length=lam, seed=seed, n_elements=args.elements,
                           fracture_model=model).run(**options) for seed in range(args.seeds)]
            lengths = [r.fragment_lengths for r in runs]
            wavelengths = [w for w in map(measured_buckling_wavelength, runs) if w is not None]
            rows.append({"speed_m_s": speed, "min_fragment_length_m": lam,
                         "n_fragments": float(np.mean([len(x) for x in lengths])),
                         "mean_fragment_length_m": float(np.mean([x.mean() for x in lengths])),
                         "median_fragment_length_m": float(np.mean([np.median(x) for x in lengths])),
                         "share_at_lambda": float(np.mean([np.mean(x <= 1.05 * lam) for x in lengths])),
                         "measured_buckling_wavelength_m": float(np.mean(wavelengths)) if wavelengths else None})
    report = {"n_elements": args.elements, "seeds": args.seeds, "weibull_modulus": args.weibull_modulus,
              "incubation_time_s": model.averaging_time(), "wall_s": time.perf_counter() - t0, "rows": rows}
    if args.json:
        print(json.dumps(report))
        return
    print(f"{args.elements} elements, {args.seeds} seeds, Weibull modulus {args.weibull_modulus}, "
          f"incubation time {model.averaging_time() * 1e6:g} us, {report['wall_s']:.0f} s")
    print(f"{'V m/s':>6} {'lambda mm':>9} {'pieces':>7} {'mean mm':>8} {'median mm':>9} {'<= lambda':>9} {'wavelength mm':>13}")
    for row in rows:
        wavelength = row["measured_buckling_wavelength_m"]
        print(f"{row['speed_m_s']:6.0f} {row['min_fragment_length_m'] * 1e3:9.2f} {row['n_fragments']:7.1f} "
              f"{row['mean_fragment_length_m'] * 1e3:8.2f} {row['median_fragment_length_m'] * 1e3:9.2f} "
              f"{row['share_at_lambda']:9.2f} {'' if wavelength is None else f'{wavelength * 1e3:13.2f}'}")


if __name__ == "__main__":
    main()
