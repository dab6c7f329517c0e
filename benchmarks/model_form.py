"""The model-form study: the paper's cascades in both rod models (the discrete elastic rod,
'kirchhoff', and the shear-deformable 'cosserat' rod) and both fracture models, at converged meshes
with their ladders.

    python benchmarks/model_form.py [--json] [--quick]

For each rod model, fracture model, twist (0, 180, 300 deg) and lambda (3, 3.6 cm), a replay of the
paper's trial at D = 18 cm: fragments, the crack times, C and C_peak, at the automatic mesh and at
twice it (the dynamic model; --quick: the automatic mesh only); the paper's instantaneous model
on the ladder N = 50, 100, 200, 400 at zero twist, where the Kirchhoff rod does not converge, to
see whether shear (which bounds the bending waves' group velocity) makes it. Prints a Markdown
table (or one JSON object with --json) and the wall time of each run.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

ROD_MODELS = ("kirchhoff", "cosserat")
TWISTS_DEG = (0.0, 180.0, 300.0)
LAMBDAS = (0.03, 0.036)
END_DISTANCE = 0.18
PAPER_LADDER = (50, 100, 200, 400)
QUENCH_SPEEDS = (1e-3, 3e-3, 1e-2, 3e-2)


def cascade_row(rod_model: str, fracture_model: str, twist_deg: float, lam: float, n_elements) -> dict:
    """One replay's outcome: fragments, crack times [us], C, C_peak, mesh, dt, wall time [s]."""
    import rodbreak as rb

    start = time.perf_counter()
    result = rb.replay(rb.spaghetti(), END_DISTANCE, math.radians(twist_deg), min_fragment_length=lam,
                       n_elements=n_elements, fracture_model=fracture_model, rod_model=rod_model)
    summary = result.summary()
    return {"rod_model": rod_model, "fracture_model": fracture_model, "twist_deg": twist_deg, "lambda_cm": lam * 100,
            "n_elements": summary["n_elements"], "dt_s": summary["dt_s"], "n_fragments": summary["n_fragments"],
            "crack_times_us": [round(e.time * 1e6, 2) for e in result.events],
            "C": summary["C"], "C_peak": summary["C_peak"], "wall_s": time.perf_counter() - start}


def quench_row(rod_model: str, speed: float) -> dict:
    """One quench at the automatic mesh (lambda(v) of the paper): fragments, first crack's end distance."""
    import rodbreak as rb

    start = time.perf_counter()
    result = rb.Quench(rb.spaghetti(), speed=speed, cascade={"rod_model": rod_model}).run()
    summary = result.summary()
    return {"rod_model": rod_model, "speed_m_s": speed, "n_fragments": summary["n_fragments"],
            "lambda_cm": result.min_fragment_length * 100, "n_elements": summary["n_elements"],
            "end_distance_m": summary["end_distance_m"], "wall_s": time.perf_counter() - start}


def quench_exponents(rows: list[dict]) -> dict:
    """The fitted exponent of N ~ v^a per rod model (least squares in log-log) and N at the slowest speed."""
    import numpy as np

    out = {}
    for model in ROD_MODELS:
        mine = [r for r in rows if r["rod_model"] == model]
        v = np.log([r["speed_m_s"] for r in mine])
        n = np.log([r["n_fragments"] for r in mine])
        out[model] = {"exponent": float(np.polyfit(v, n, 1)[0]),
                      "n_at_slowest": min(mine, key=lambda r: r["speed_m_s"])["n_fragments"]}
    return out


def study(quick: bool) -> dict:
    """Every row of the study."""
    import warnings

    from rodbreak.rods.der.resolution import ResolutionWarning, auto_elements
    from rodbreak.model.fracture import fracture_model
    import rodbreak as rb

    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResolutionWarning)
        for rod_model in ROD_MODELS:
            for twist in TWISTS_DEG:
                for lam in LAMBDAS:
                    auto = auto_elements(rb.spaghetti(), lam, fracture_model("dynamic"))
                    for n in (auto,) if quick else (auto, 2 * auto):
                        rows.append(cascade_row(rod_model, "dynamic", twist, lam, n))
                    rows.append(cascade_row(rod_model, "paper", twist, lam, 50))
            for n in PAPER_LADDER[:2] if quick else PAPER_LADDER:
                rows.append(cascade_row(rod_model, "paper", 0.0, 0.03, n))
    return {"end_distance_m": END_DISTANCE, "rows": rows}


def markdown(report: dict) -> str:
    """The rows as a Markdown table."""
    lines = ["| rod model | fracture model | Tw [deg] | lambda [cm] | N | dt [us] | pieces | crack times [us] "
             "| C | C_peak | wall [s] |", "|" + " --- |" * 11]
    for r in report["rows"]:
        times = ", ".join(f"{t:g}" for t in r["crack_times_us"])
        c = "-" if r["C"] is None else f"{r['C']:.3f}"
        cp = "-" if r["C_peak"] is None else f"{r['C_peak']:.3f}"
        lines.append(f"| {r['rod_model']} | {r['fracture_model']} | {r['twist_deg']:g} | {r['lambda_cm']:g} | "
                     f"{r['n_elements']} | {r['dt_s'] * 1e6:.3g} | {r['n_fragments']} | {times} | {c} | {cp} | "
                     f"{r['wall_s']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="the automatic meshes only, the paper ladder to 100")
    parser.add_argument("--quench", action="store_true", help="only the quench: N(v) at 1, 3, 10, 30 mm/s, one "
                        "run each, per rod model, and the fitted exponent")
    args = parser.parse_args()
    if args.quench:
        rows = [quench_row(model, v) for model in ROD_MODELS for v in QUENCH_SPEEDS]
        report = {"quench": rows, "exponents": quench_exponents(rows)}
        print(json.dumps(report) if args.json else json.dumps(report, indent=1))
        return
    report = study(args.quick)
    print(json.dumps(report) if args.json else markdown(report))


if __name__ == "__main__":
    main()
