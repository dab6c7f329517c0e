"""Golden summaries: record the outcomes of a fixed set of runs, and check a later version against them.

    python benchmarks/golden.py --record benchmarks/golden.json   # before a restructuring
    python benchmarks/golden.py --check benchmarks/golden.json    # after it

Each case is a flat dict of numbers (fragments, event times and positions, kappa_c, C, energies,
equilibrium measures, calibrated constants). --check prints, per case, the largest relative
difference and exits 1 where one exceeds --rtol (default 1e-12); "bitwise" where all are equal.
Events in the same time step are compared as a set (normalise); keys a later version adds
(new outputs) are not compared.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

EXAMPLE_DATA = Path(__file__).resolve().parent.parent / "examples" / "data"


def flat(prefix: str, value, out: dict) -> None:
    """Flatten nested dicts and lists of numbers into out under dotted keys."""
    if isinstance(value, dict):
        for key, item in value.items():
            flat(f"{prefix}.{key}" if prefix else str(key), item, out)
    elif isinstance(value, (list, tuple, np.ndarray)):
        for i, item in enumerate(value):
            flat(f"{prefix}[{i}]", item, out)
    elif isinstance(value, (bool, np.bool_)):
        out[prefix] = bool(value)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        out[prefix] = float(value)
    elif value is None or isinstance(value, str):
        out[prefix] = value


def cascade_case(result) -> dict:
    """Numbers of a CascadeResult: its summary, final energies, the initial and final shapes."""
    summary = result.summary()
    summary["energies_last"] = result.energies[-1]
    summary["energies_sum"] = result.energies.sum(axis=0)
    summary["final_positions_sum"] = float(np.abs(result.final.positions).sum())
    summary["n_samples"] = len(result.times)
    return summary


def cases() -> dict:
    """The golden cases: name -> flat dict of numbers."""
    import rodbreak as rb
    from rodbreak.studies import calibrate as cal
    from rodbreak.solvers.statics import equilibrium, fracture_end_distance, loading_path

    mat = rb.spaghetti()
    out = {}

    def add(name: str, payload) -> None:
        record = {}
        flat("", payload, record)
        out[name] = record

    for d, tw, n in ((0.18, 0.0, 50), (0.12, 300.0, 50), (0.18, 355.0, 100), (0.15, 0.0, 406)):
        eq = equilibrium(mat, d, np.radians(tw), n_elements=n)
        add(f"equilibrium D={d} Tw={tw} N={n}",
            dict(kappa_max=eq.kappa_max, energy=eq.energy, end_force=eq.end_force,
                 end_torque=eq.end_torque, peak_stress=eq.peak_stress, iterations=eq.iterations,
                 out_of_plane=eq.out_of_plane, positions_sum=float(np.abs(eq.positions).sum())))
    path = loading_path(mat, np.radians(300), end_distances=12, n_elements=50)
    add("loading path Tw=300", dict(kappa_max=path.kappa_max, end_force=path.end_force,
                                    energy=path.energy))
    d, eq = fracture_end_distance(mat, 1.9e7, np.radians(300), n_elements=50)
    add("fracture end distance Tw=300", dict(end_distance=d, peak_stress=eq.peak_stress))

    paper = dict(fracture_model="paper", n_elements=50)
    add("replay paper Tw=0", cascade_case(rb.replay(mat, 0.18, 0.0, min_fragment_length=0.036, **paper)))
    add("predict paper Tw=300", cascade_case(rb.predict(mat, np.radians(300), critical_stress=1.9e7,
                                                        min_fragment_length=0.036, **paper)))
    add("replay paper disorder", cascade_case(rb.replay(
        mat, 0.18, 0.0, min_fragment_length=0.03, strength_disorder=0.03, seed=3, **paper)))
    add("replay paper free fragments", cascade_case(rb.replay(
        mat, 0.18, 0.0, min_fragment_length=0.036, freeze_fragments=False, duration=5e-4, **paper)))
    add("replay dynamic Tw=0", cascade_case(rb.replay(mat, 0.18, 0.0, min_fragment_length=0.036)))
    add("replay dynamic Tw=300", cascade_case(rb.replay(mat, 0.2, np.radians(300),
                                                        min_fragment_length=0.036)))
    add("replay paper criteria Tw=120", {c: cascade_case(rb.replay(
        mat, 0.18, np.radians(120), min_fragment_length=0.036, criterion=c, **paper))
        for c in ("paper", "von_mises", "principal")})

    add("quench paper 0.5 m/s", cascade_case(rb.Quench(
        mat, speed=0.5, critical_stress=1.9e7, fracture_model="paper", n_elements=50).run()))
    add("run_point", rb.run_point({"protocol": "twist", "twist": 1.0, "end_distance": 0.17,
                                   "min_fragment_length": 0.03, "fracture_model": "paper",
                                   "n_elements": 50, "seed": 2, "strength_disorder": 0.02}))

    release = rb.Release(mat, 0.18, duration=3e-4, n_elements=200, fracture_model="paper",
                         sample_interval=1e-6).run()
    add("release", dict(ratio=release.max_curvature_ratio(exclusion=0.01),
                        energies=release.dynamics.energies[-1], position=release.position))

    rod = equilibrium(mat, 0.18, np.radians(90), n_elements=50)
    dyn = rb.simulate(rod.rod, rod.boundary, duration=2e-4, dt=1e-6, sample_interval=1e-5)
    add("simulate", dict(energies=dyn.energies[-1], curvature=dyn.curvature[-1]))

    radius = cal.radius_from_csv(EXAMPLE_DATA / "calipers.csv")
    density = cal.density_from_csv(EXAMPLE_DATA / "weighing.csv", radius.value, radius.stderr)
    youngs = cal.buckling_from_csv(EXAMPLE_DATA / "buckling.csv", radius.value, radius.stderr)
    shear = cal.pendulum_from_csv(EXAMPLE_DATA / "pendulum.csv", 2.0e-6, radius.value, 0.05e-6,
                                  radius.stderr)
    calibration = cal.calibrate_material(0.24, radius, density, youngs, shear_modulus=shear,
                                         critical_stress=1.9e7, min_fragment_length=0.03)
    add("calibration", {name: (e.value, e.stderr) for name, e in calibration.estimates.items()})
    trials = cal.import_trials(EXAMPLE_DATA / "trials.csv", calibration.material)
    add("trials", {column: trials[column].to_numpy() for column in trials.columns
                   if np.issubdtype(trials[column].dtype, np.number)})
    return out


def normalise(record: dict) -> dict:
    """Fracture events in (time, position) order without their piece index: cracks in the same
    step (mirror pairs) are taken in the order of their stress ratios, which rounding decides."""
    out, events = {}, {}
    for key, value in record.items():
        match = re.match(r"(.*)events\[(\d+)\]\.(.*)", key)
        if match:
            events.setdefault((match.group(1), int(match.group(2))), {})[match.group(3)] = value
        else:
            out[key] = value
    by_prefix: dict = {}
    for (prefix, _), event in sorted(events.items()):
        by_prefix.setdefault(prefix, []).append(event)
    for prefix, items in by_prefix.items():
        items.sort(key=lambda e: (e.get("time_s"), e.get("position_m")))
        for i, event in enumerate(items):
            for field, value in event.items():
                if field != "piece":
                    out[f"{prefix}events[{i}].{field}"] = value
    return out


def compare(recorded: dict, now: dict, rtol: float) -> int:
    """Print per case the largest relative difference; number of cases beyond rtol."""
    bad = 0
    for name, ref in recorded.items():
        ref = normalise(ref)
        new = now.get(name)
        new = None if new is None else normalise(new)
        if new is None or not set(ref) <= set(new):
            print(f"{name}: recorded keys missing ({sorted(set(ref) - set(new or {}))[:6]})")
            bad += 1
            continue
        worst, where = 0.0, ""
        for key, a in ref.items():
            b = new[key]
            if a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)):
                continue
            if not (isinstance(a, float) and isinstance(b, float)):
                worst, where = math.inf, key
                break
            diff = abs(a - b) / max(abs(a), abs(b), 1e-300)
            if diff > worst:
                worst, where = diff, key
        status = "bitwise" if worst == 0.0 else f"max rel diff {worst:.3g} at {where}"
        print(f"{name}: {status}")
        bad += worst > rtol
    return bad


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--record", type=Path)
    group.add_argument("--check", type=Path)
    parser.add_argument("--rtol", type=float, default=1e-12)
    args = parser.parse_args()
    now = cases()
    if args.record:
        args.record.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"recorded {len(now)} cases in {args.record}")
        return
    bad = compare(json.loads(args.check.read_text()), now, args.rtol)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
