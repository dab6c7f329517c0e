"""rodbreak's Cosserat rod against PyElastica on the same case, alternating rounds in one run.

    python benchmarks/bench_cosserat.py [--json] [--elements 50 100 200 400] [--rounds 3] [--amplitude 0.006]

THE case of benchmarks/cosserat_peer.py (a spaghetti rod bent in y and z, twisted 270 deg, released
from rest between ends held in position, no damping), 2 ms, both codes at N elements, each at its
own stable dt (rodbreak: 0.8 of the Cosserat model's bound; PyElastica: 0.9 of its bisected limit).
Reports per N: the wall time of each (median of the rounds, run alternately), their ratio, the dt
of each, rodbreak's cost per node-step, and the largest midpoint deviation between the two
trajectories relative to the amplitude (a bend of --amplitude in y; 6 mm by default: at the
2 cm of bench_dynamics the rod starts 1.7-3.5 % stretched, where the two discretisations' finite-
strain laws differ by about 5 % of the amplitude; at 6 mm, 0.3 %). The discrete elastic rod's time
at the same N (its own stable dt) is reported beside, for the cost's growth with N.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cosserat_peer as peer  # noqa: E402

DURATION = 2e-3
#: the fraction of the Cosserat model's stable-step bound rodbreak runs at
RODBREAK_DT_FRACTION = 0.8


def rodbreak_run(n_elements: int, amplitude: float, model: str = "cosserat") -> tuple[float, float, np.ndarray, np.ndarray]:
    """(wall [s], dt [s], times (n,), midpoint (n, 3)) of 2 ms of THE case in a rodbreak rod model."""
    import rodbreak as rb
    from rodbreak.rods.cosserat.rod import CosseratRod

    der = peer.der_rod(n_elements, amplitude)
    rod = CosseratRod.from_der(der) if model == "cosserat" else der
    ends = (rb.Pinned("start"), rb.Pinned("end"))  # positions held, rotations and twist free
    dt = RODBREAK_DT_FRACTION * rod.model.stable_time_step(rod)
    rb.simulate(rod, ends, n_steps=10, dt=dt)  # compiled or loaded from the cache
    start = time.perf_counter()
    run = rb.simulate(rod, ends, duration=DURATION, dt=dt, sample_interval=peer.SAMPLE_INTERVAL)
    wall = time.perf_counter() - start
    return wall, dt, run.times, peer.midpoint(run.positions)


def pyelastica_run(n_elements: int, amplitude: float, dt: float) -> tuple[float, np.ndarray, np.ndarray]:
    """(wall [s], times, midpoint) of 2 ms of THE case in PyElastica at dt [s]."""
    times, positions, wall, _, sane = peer._run(n_elements, DURATION, dt, peer.SAMPLE_INTERVAL, amplitude)
    if not sane:
        raise RuntimeError(f"PyElastica blew up at N = {n_elements}, dt = {dt:g} s")
    return wall, times, peer.midpoint(positions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--elements", type=int, nargs="+", default=[50, 100, 200, 406])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--amplitude", type=float, default=0.006)
    args = parser.parse_args()
    report = {"amplitude_m": args.amplitude, "duration_s": DURATION, "per_n": {}}
    for n in args.elements:
        dt_elastica = peer.DT_FRACTION * peer.stable_time_step(n, amplitude=args.amplitude)
        ours, theirs, der = [], [], []
        for _ in range(args.rounds):
            wall, dt, times, mid = rodbreak_run(n, args.amplitude)
            ours.append(wall)
            wall_e, times_e, mid_e = pyelastica_run(n, args.amplitude, dt_elastica)
            theirs.append(wall_e)
            der.append(rodbreak_run(n, args.amplitude, "kirchhoff")[0])
        deviation = peer.trajectory_deviation(times, mid, times_e, mid_e, amplitude=args.amplitude)
        report["per_n"][str(n)] = {
            "rodbreak_s": float(np.median(ours)), "pyelastica_s": float(np.median(theirs)),
            "ratio": float(np.median(theirs) / np.median(ours)), "rodbreak_dt_s": dt, "pyelastica_dt_s": dt_elastica,
            "rodbreak_ns_per_node_step": float(np.median(ours)) / (DURATION / dt) / (n + 1) * 1e9,
            "discrete_elastic_rod_s": float(np.median(der)), "deviation_of_amplitude": deviation}
    if args.json:
        print(json.dumps(report))
        return
    for n, row in report["per_n"].items():
        print(f"N = {n}: rodbreak {row['rodbreak_s']:.3f} s (dt {row['rodbreak_dt_s'] * 1e6:.3f} us, "
              f"{row['rodbreak_ns_per_node_step']:.0f} ns/node-step), PyElastica {row['pyelastica_s']:.3f} s "
              f"(dt {row['pyelastica_dt_s'] * 1e6:.3f} us): {row['ratio']:.2f}x; discrete elastic rod "
              f"{row['discrete_elastic_rod_s']:.3f} s; trajectories differ by {row['deviation_of_amplitude']:.2%} "
              "of the amplitude")


if __name__ == "__main__":
    main()
