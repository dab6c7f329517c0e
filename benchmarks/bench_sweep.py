"""Speed of a twist-protocol phase diagram: a 20 x 20 (Tw, D) sweep of replayed cascades on local processes.

    python benchmarks/bench_sweep.py [--json] [--workers 2] [--size 20] [--model dynamic|paper]

--model dynamic (default): the converged model at its automatic mesh; paper: the paper's model
at 50 elements and 1 us.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def phase_diagram_points(size: int, model: str = "dynamic") -> list[dict]:
    """size x size grid of (twist 0..360 deg, end distance 16..23.5 cm) replay points, lambda = 3 cm."""
    from rodbreak.studies.sweep import grid_points

    extra = {"n_elements": [50]} if model == "paper" else {}
    return grid_points(protocol=["twist"], twist=list(np.radians(np.linspace(0.0, 360.0, size))),
                       end_distance=list(np.linspace(0.16, 0.235, size)),
                       min_fragment_length=[0.03], fracture_model=[model], **extra)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--size", type=int, default=20)
    parser.add_argument("--model", choices=("dynamic", "paper"), default="dynamic")
    args = parser.parse_args()
    from rodbreak.studies.sweep import run_sweep

    points = phase_diagram_points(args.size, args.model)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        table = run_sweep("rodbreak.experiments.protocols:run_point", points, out, workers=args.workers,
                          progress=False)
        wall = time.perf_counter() - t0
    ok = table["status"] == "ok"
    report = {"model": args.model, "wall_s": wall, "points_per_s": len(points) / wall, "points": len(points),
              "workers": args.workers, "ok": int(ok.sum()),
              "mean_point_s": float(table.loc[ok, "wall_time"].mean()),
              "binary_fraction": float((table.loc[ok, "n_fragments"] == 2).mean())}
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>16}: {value}")


if __name__ == "__main__":
    main()
