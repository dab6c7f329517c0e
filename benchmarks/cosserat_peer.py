"""PyElastica (the `bench` extra) as the peer of rodbreak's Cosserat rod on one case.

    python benchmarks/cosserat_peer.py [--json] [--elements 50 100 200 400]

THE case: a spaghetti rod (rb.spaghetti(): E = 3.8 GPa, nu = 0.3, rho = 1.5 g/cm^3, r = 0.7 mm,
L = 24 cm) with the geometry of bench_dynamics.bent_twisted_rod: vertex i at x = s_i = i L / N,
y = 2 cm sin(pi s / L), z = 2 mm sin(2 pi s / L) (so stretched: rest lengths stay L / N), each edge's
material frame turned by 270 deg s_mid / L about its tangent from the frame time-parallel transported
off the straight rod (d1 = z); released from rest with both end nodes held in place (positions fixed,
rotations free); no damping; 2 ms. PyElastica's shear modulus is E / (2 (1 + nu)) and its shear
coefficient (27/28 by default) is set to the Timoshenko one of a circle, 6 (1 + nu) / (7 + 6 nu).

The CLI refines PyElastica (each N at 0.9 of its own stable dt, found by bisection) and prints the
ladder: midpoint displacement at 0.5, 1, 2 ms, its change against the next N, the largest trajectory
deviation against the next N relative to the 2 cm amplitude, wall time per 2 ms, stable dt, and the
cost's growth with N (log-log slope). rodbreak's side plugs in through compare().

Measured (PyElastica 1.0, one core of the 2-core dev machine): stable dt 0.687, 0.590, 0.460, 0.311,
0.172 us at N = 50, 100, 200, 400, 800 (bounded by 2 / the shear cut-off, 0.75 us, at small N and
falling like h at large N); wall time per 2 ms at 0.9 of it 0.16, 0.23, 0.41, 0.95, 2.9 s (50 to 223 us
per step: cost ~ N^0.5 at small N, where PyElastica's fixed cost per step dominates, ~ N^1.6 from 400 to
800, tending to N^2); largest midpoint deviation from the next N 2.8, 0.92, 0.21, 0.05 % of the amplitude
(O(h^2)), so N = 200 has settled to the 1 % the comparison asks; halving dt at N = 200 moves it 2e-5 of
the amplitude.

The case is stretched: with the vertices at x = s its edges start 1.7 % (mean) to 3.5 % (at the ends)
longer than their rest length, and the ~100 N tension that follows drives the midpoint like a string.
At such strains two Cosserat discretisations may legitimately differ (PyElastica divides the internal
force by the dilatation e and the couple by e^3 of the Voronoi domain); --amplitude scales the bend
(z stays a tenth of y) to a milder pre-strain (6 mm: 0.3 %).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import functools  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

#: the case's bending amplitude in y [m]: the scale compare() reports deviations in
AMPLITUDE = 0.02
#: the case's duration [s]
DURATION = 2e-3
#: the ladder's sample interval [s]; each N's dt divides it
SAMPLE_INTERVAL = 5e-6
#: the fraction of the stable time step each run takes
DT_FRACTION = 0.9
#: a run has blown up when a vertex moved further than this [m] (the rod is 24 cm long)
BLOW_UP = 0.2


def der_rod(n_elements: int, amplitude: float = AMPLITUDE):
    """THE case as rodbreak's discrete elastic rod (bench_dynamics.bent_twisted_rod), its bend (y and z)
    scaled to amplitude [m] in y; the state rodbreak's Cosserat rod starts from (CosseratRod.from_der)."""
    from bench_dynamics import bent_twisted_rod

    rod, _ = bent_twisted_rod(n_elements)
    if amplitude != AMPLITUDE:
        rod.positions[:, 1:] *= amplitude / AMPLITUDE
        rod.update_frames()
    return rod


def initial_state(n_elements: int, amplitude: float = AMPLITUDE) -> tuple[np.ndarray, np.ndarray]:
    """THE case's vertex positions (3, N + 1) [m] and directors (3, 3, N) (rows d1, d2, d3 = tangent),
    in PyElastica's layout, taken from der_rod."""
    rod = der_rod(n_elements, amplitude)
    m1, m2 = rod.material_frames()
    directors = np.stack([m1, m2, rod.tangents], axis=1)        # (N, 3 rows, 3 components)
    return rod.positions.T.copy(), np.transpose(directors, (1, 2, 0)).copy()


def pyelastica_system(n_elements: int, amplitude: float = AMPLITUDE):
    """(simulator, rod): THE case as a finalised PyElastica system, ends held in position only."""
    import elastica as ea
    import rodbreak as rb
    from rodbreak.model.theory import timoshenko_shear_coefficient

    class Simulator(ea.BaseSystemCollection, ea.Constraints):
        """A rod and its constraints (no damping)."""

    mat = rb.spaghetti()
    previous, logging.root.manager.disable = logging.root.manager.disable, logging.WARNING
    try:   # its warning that rho I h (1e-16 kg m^2 here) is below its absolute tolerance is only that
        rod = ea.CosseratRod.straight_rod(n_elements, np.zeros(3), np.array([1.0, 0.0, 0.0]),
                                          np.array([0.0, 0.0, 1.0]), mat.length, mat.radius, mat.density,
                                          youngs_modulus=mat.youngs_modulus, shear_modulus=mat.shear_modulus)
    finally:
        logging.root.manager.disable = previous
    alpha_g_a = timoshenko_shear_coefficient(mat.poisson_ratio) * mat.shear_modulus * mat.area
    rod.shear_matrix[0, 0, :] = alpha_g_a
    rod.shear_matrix[1, 1, :] = alpha_g_a
    positions, directors = initial_state(n_elements, amplitude)
    rod.position_collection[...] = positions
    rod.director_collection[...] = directors
    simulator = Simulator()
    simulator.append(rod)
    simulator.constrain(rod).using(ea.FixedConstraint, constrained_position_idx=(0, -1))
    simulator.finalize()
    return simulator, rod


def _run(n_elements: int, duration: float, dt: float, sample_interval: float, amplitude: float = AMPLITUDE):
    """(times (n,) [s], positions (n, N + 1, 3) [m], wall [s], dt [s], sane): ceil(duration / dt) steps of dt,
    sampled every round(sample_interval / dt) steps and at the last; stops early once a vertex left BLOW_UP."""
    import elastica as ea

    simulator, rod = pyelastica_system(n_elements, amplitude)
    n_steps = math.ceil(duration / dt - 1e-9)
    stride = max(1, round(sample_interval / dt))
    stepper = ea.PositionVerlet()
    start = rod.position_collection.copy()
    frames, times = [start.T.copy()], [0.0]
    now, step_dt, sane = np.float64(0.0), np.float64(dt), True
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        for first in range(0, n_steps, stride):
            last = min(first + stride, n_steps)
            for _ in range(last - first):
                now = stepper.step(simulator, now, step_dt)
            moved = np.abs(rod.position_collection - start)
            if not np.all(np.isfinite(moved)) or moved.max() > BLOW_UP:
                sane = False
                break
            frames.append(rod.position_collection.T.copy())
            times.append(last * dt)
    wall = time.perf_counter() - t0
    return np.array(times), np.array(frames), wall, dt, sane


def estimated_stable_time_step(n_elements: int) -> float:
    """A first guess [s] of PyElastica's stable dt: 2 / omega_max with omega_max^2 the shear cut-off
    alpha G A / (rho I) plus the highest axial-bending frequency (2 c_0 / h)^2 of the mesh."""
    import rodbreak as rb
    from rodbreak.model.theory import timoshenko_cutoff_frequency

    mat = rb.spaghetti()
    h = mat.length / n_elements
    omega_max = math.hypot(timoshenko_cutoff_frequency(mat), 2.0 * mat.axial_wave_speed / h)
    return 2.0 / omega_max


@functools.cache
def stable_time_step(n_elements: int, duration: float = DURATION, rtol: float = 0.01,
                     amplitude: float = AMPLITUDE) -> float:
    """The largest dt [s] (to rtol) at which THE case runs `duration` [s] without blowing up, by bisection."""
    guess = estimated_stable_time_step(n_elements)

    def stable(dt: float) -> bool:
        return _run(n_elements, duration, dt, dt, amplitude)[4]

    low, high = 0.5 * guess, 2.0 * guess
    while not stable(low):
        low, high = 0.5 * low, low
    while stable(high):
        low, high = high, 2.0 * high
    while high - low > rtol * low:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def pyelastica_trajectory(n_elements: int, duration: float = DURATION, dt: float | None = None,
                          sample_interval: float = SAMPLE_INTERVAL,
                          amplitude: float = AMPLITUDE) -> tuple[np.ndarray, np.ndarray]:
    """THE case in PyElastica with n_elements: sample times (n,) [s] and vertex positions (n, N + 1, 3) [m];
    dt [s] defaults to DT_FRACTION of the stable one; samples every round(sample_interval / dt) steps."""
    dt = DT_FRACTION * stable_time_step(n_elements, amplitude=amplitude) if dt is None else dt
    times, positions, _, _, sane = _run(n_elements, duration, dt, sample_interval, amplitude)
    if not sane:
        raise RuntimeError(f"the PyElastica run with {n_elements} elements at dt = {dt:.3g} s blew up")
    return times, positions


def midpoint(positions: np.ndarray) -> np.ndarray:
    """The middle vertex's positions (n, 3) [m] from positions (n, N + 1, 3), N even."""
    return positions[:, (positions.shape[1] - 1) // 2, :]


def quarter_point(positions: np.ndarray) -> np.ndarray:
    """The centreline at rest arc length s = L / 4 (linear between vertices): (n, 3) [m] from positions
    (n, N + 1, 3). (The case is symmetric under the half turn about y through the midpoint, which therefore
    moves in y only; the quarter point moves in x, y and z.)"""
    index = (positions.shape[1] - 1) / 4.0
    low = int(math.floor(index))
    weight = index - low
    return (1.0 - weight) * positions[:, low, :] + weight * positions[:, min(low + 1, positions.shape[1] - 1), :]


def trajectory_deviation(times_a, midpoint_a, times_b, midpoint_b, amplitude: float = AMPLITUDE) -> float:
    """Largest distance between two midpoint trajectories (n, 3) [m] over the times both cover, relative
    to amplitude [m] (b linearly interpolated to a's times [s])."""
    times_a, midpoint_a = np.asarray(times_a, float), np.asarray(midpoint_a, float)
    times_b, midpoint_b = np.asarray(times_b, float), np.asarray(midpoint_b, float)
    inside = (times_a >= times_b[0] - 1e-12) & (times_a <= times_b[-1] + 1e-12)
    other = np.stack([np.interp(times_a[inside], times_b, midpoint_b[:, j]) for j in range(3)], axis=1)
    return float(np.max(np.linalg.norm(midpoint_a[inside] - other, axis=1)) / amplitude)


def compare(rodbreak_times, rodbreak_midpoint, n_elements: int, sample_interval: float = 1e-6,
            reference: tuple[np.ndarray, np.ndarray] | None = None, amplitude: float = AMPLITUDE) -> float:
    """Largest deviation of rodbreak's midpoint trajectory (times (n,) [s], positions (n, 3) [m] of the
    middle vertex, from t = 0, of der_rod(n, amplitude) as a Cosserat rod between Pinned ends, twist free)
    from PyElastica's with n_elements, relative to amplitude [m] (THE case's 2 cm by default);
    reference = (times, midpoint) of a PyElastica run already made skips the run."""
    rodbreak_times = np.asarray(rodbreak_times, float)
    if reference is None:
        times, positions = pyelastica_trajectory(n_elements, float(rodbreak_times.max()),
                                                  sample_interval=sample_interval, amplitude=amplitude)
        reference = (times, midpoint(positions))
    return trajectory_deviation(rodbreak_times, rodbreak_midpoint, *reference, amplitude=amplitude)


def _at(times, trajectory, probes) -> np.ndarray:
    """A trajectory (n, 3) at times (n,) [s] linearly interpolated to the probe times (p,) [s]: (p, 3)."""
    return np.stack([np.interp(probes, times, trajectory[:, j]) for j in range(3)], axis=1)


def _slope(x: np.ndarray, y: np.ndarray) -> float | None:
    """Least-squares slope of log y against log x (None below two points)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0]) if len(x) > 1 else None


def ladder(elements=(50, 100, 200, 400), duration: float = DURATION, repeats: int = 3,
           amplitude: float = AMPLITUDE) -> dict:
    """The refinement ladder: per N the stable dt, the dt run, the wall time, the midpoint displacement at
    0.5, 1, 2 ms and its change against the next N, and the largest trajectory deviation from the next N."""
    runs = {}
    for n in elements:
        dt_stable = stable_time_step(n, duration, amplitude=amplitude)
        walls = []
        for _ in range(max(1, repeats)):
            times, positions, wall, dt_used, sane = _run(n, duration, DT_FRACTION * dt_stable, SAMPLE_INTERVAL,
                                                         amplitude)
            if not sane:
                raise RuntimeError(f"the PyElastica run with {n} elements blew up at 0.9 of its stable dt")
            walls.append(wall)
        wall = float(np.median(walls))
        runs[n] = {"times": times, "midpoint": midpoint(positions), "quarter": quarter_point(positions), "row": {
            "n_elements": n, "stable_dt_s": dt_stable, "dt_s": dt_used,
            "estimated_stable_dt_s": estimated_stable_time_step(n),
            "n_steps": math.ceil(duration / dt_used - 1e-9), "wall_s": wall,
            "wall_per_2ms_s": wall * DURATION / duration,
            "us_per_step": wall / math.ceil(duration / dt_used - 1e-9) * 1e6}}
    probes = [t for t in (0.5e-3, 1e-3, 2e-3) if t <= duration + 1e-12]
    rows = []
    for i, n in enumerate(elements):
        run, row = runs[n], runs[n]["row"]
        displacement = _at(run["times"], run["midpoint"], probes) - run["midpoint"][0]
        row["midpoint_displacement_m"] = {f"{t * 1e3:g}ms": displacement[j].tolist() for j, t in enumerate(probes)}
        if i + 1 < len(elements):
            finer = runs[elements[i + 1]]
            d_f = _at(finer["times"], finer["midpoint"], probes) - finer["midpoint"][0]
            row["relative_change_vs_next"] = {
                f"{t * 1e3:g}ms": float(np.linalg.norm(displacement[j] - d_f[j]) / np.linalg.norm(d_f[j]))
                for j, t in enumerate(probes)}
            row["max_deviation_vs_next_over_amplitude"] = trajectory_deviation(
                run["times"], run["midpoint"], finer["times"], finer["midpoint"], amplitude)
            row["max_quarter_point_deviation_vs_next_over_amplitude"] = trajectory_deviation(
                run["times"], run["quarter"], finer["times"], finer["quarter"], amplitude)
        rows.append(row)
    n_arr = np.array(elements, float)
    walls = np.array([runs[n]["row"]["wall_per_2ms_s"] for n in elements])
    dts = np.array([runs[n]["row"]["stable_dt_s"] for n in elements])
    return {"case": f"spaghetti, y {amplitude * 100:g} cm sin(pi s/L), z {amplitude * 100:g} mm sin(2 pi s/L), "
                    "vertices at x = s (rest lengths L/N), twist 270 deg linear, ends held in position, no damping",
            "amplitude_m": amplitude, "duration_s": duration, "dt_fraction": DT_FRACTION,
            "ladder": rows,
            "cost_slope_loglog": _slope(n_arr, walls), "stable_dt_slope_loglog": _slope(n_arr, dts),
            "cost_local_slopes": [float(math.log(walls[i + 1] / walls[i]) / math.log(n_arr[i + 1] / n_arr[i]))
                                  for i in range(len(elements) - 1)]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--elements", type=int, nargs="+", default=[50, 100, 200, 400])
    parser.add_argument("--duration", type=float, default=DURATION, help="simulated time [s]")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per N (median)")
    parser.add_argument("--amplitude", type=float, default=AMPLITUDE, help="the bend in y [m] (z a tenth)")
    args = parser.parse_args()
    report = ladder(tuple(args.elements), args.duration, args.repeats, args.amplitude)
    if args.json:
        print(json.dumps(report))
        return
    print(report["case"])
    for row in report["ladder"]:
        print(f"N = {row['n_elements']:4d}: stable dt {row['stable_dt_s'] * 1e6:.4g} us (guess "
              f"{row['estimated_stable_dt_s'] * 1e6:.4g}), run at {row['dt_s'] * 1e6:.4g} us, "
              f"{row['wall_per_2ms_s']:.3g} s per 2 ms ({row['us_per_step']:.3g} us/step)")
        for key, value in row["midpoint_displacement_m"].items():
            change = row.get("relative_change_vs_next", {}).get(key)
            print(f"    midpoint displacement at {key}: {np.round(np.array(value) * 1e3, 4)} mm"
                  + (f", change vs next N {change:.2%}" if change is not None else ""))
        if "max_deviation_vs_next_over_amplitude" in row:
            print(f"    largest trajectory deviation from next N: midpoint "
                  f"{row['max_deviation_vs_next_over_amplitude']:.3%}, quarter point "
                  f"{row['max_quarter_point_deviation_vs_next_over_amplitude']:.3%} of the amplitude")
    if report["cost_slope_loglog"] is not None:
        print(f"cost ~ N^{report['cost_slope_loglog']:.2f} (local {np.round(report['cost_local_slopes'], 2)}), "
              f"stable dt ~ N^{report['stable_dt_slope_loglog']:.2f}")


if __name__ == "__main__":
    main()
