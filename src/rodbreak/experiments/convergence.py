"""Convergence reports: one experiment at a ladder of resolutions, and whether its outcome has converged.

A cascade outcome counts as converged between two successive levels when the fragment count is
the same, the crack times agree within `time_tolerance` (relative, with one coarse time step of
slack), and kappa_c and C agree within `value_tolerance`. The verdict of a ladder is that of
its two finest levels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import ParameterError

TIME_TOLERANCE = 0.05
VALUE_TOLERANCE = 0.02


@dataclass
class ConvergenceReport:
    """Rows (one per level, coarse to fine: n_elements, dt_s, edges_per_lambda, n_fragments,
    crack_times_s, crack_positions_m, kappa_c_per_m, C and the changes from the level before)
    and the verdict of the two finest levels."""

    rows: list[dict]
    converged: bool
    verdict: str
    settings: dict = field(default_factory=dict)

    def table(self):
        """The rows as a pandas DataFrame (lists joined as text)."""
        import pandas as pd

        flat = []
        for row in self.rows:
            flat.append({k: (" ".join(f"{x:.6g}" for x in v) if isinstance(v, list) else v)
                         for k, v in row.items()})
        return pd.DataFrame(flat)

    def summary(self) -> dict:
        """JSON-ready report."""
        return {"converged": self.converged, "verdict": self.verdict, "levels": self.rows,
                **self.settings}


def _sorted_events(result) -> tuple[list[float], list[float]]:
    """Crack times [s] and positions [m], ordered by time then position."""
    pairs = sorted((e.time, e.position) for e in result.events)
    return [t for t, _ in pairs], [s for _, s in pairs]


def compare_levels(coarse: dict, fine: dict, time_tolerance: float = TIME_TOLERANCE,
                   value_tolerance: float = VALUE_TOLERANCE) -> dict:
    """Changes from one level to the next: same_count, max_time_change (relative), kappa_c and C changes, ok."""
    same = coarse["n_fragments"] == fine["n_fragments"] and len(coarse["crack_times_s"]) == len(fine["crack_times_s"])
    time_change = None
    times_ok = same
    if same:
        slack = coarse["dt_s"]
        changes = [abs(a - b) / max(b, slack) for a, b in zip(coarse["crack_times_s"], fine["crack_times_s"])]
        ok_each = [abs(a - b) <= time_tolerance * b + slack
                   for a, b in zip(coarse["crack_times_s"], fine["crack_times_s"])]
        time_change = max(changes) if changes else 0.0
        times_ok = all(ok_each)
    kappa_change = _relative(coarse["kappa_c_per_m"], fine["kappa_c_per_m"])
    c_change = _relative(coarse["C"], fine["C"])
    values_ok = all(x is None or x <= value_tolerance for x in (kappa_change, c_change))
    return {"same_count": same, "max_time_change": time_change, "kappa_c_change": kappa_change,
            "C_change": c_change, "ok": bool(same and times_ok and values_ok)}


def _relative(a, b) -> float | None:
    """|a - b| / |b|, None where either is missing."""
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return None
    return abs(a - b) / abs(b)


def level_row(result) -> dict:
    """The outcome of one cascade as a row of the report."""
    times, positions = _sorted_events(result)
    c = result.C
    return {"n_elements": int(result.settings["n_elements"]), "dt_s": float(result.settings["dt_s"]),
            "edges_per_lambda": float(result.settings["edges_per_lambda"]),
            "n_fragments": int(result.n_fragments), "crack_times_s": times,
            "crack_positions_m": positions, "kappa_c_per_m": float(result.kappa_c),
            "C": None if c is None or not math.isfinite(c) else float(c)}


def converge(experiment: Callable[[int], object], levels: list[int],
             time_tolerance: float = TIME_TOLERANCE, value_tolerance: float = VALUE_TOLERANCE,
             progress: Callable[[int, int], None] | None = None,
             settings: dict | None = None) -> ConvergenceReport:
    """Run experiment(n_elements) -> CascadeResult at each level (increasing N) and compare
    successive levels; settings (JSON-ready) describe the experiment in the report."""
    levels = [int(n) for n in levels]
    if len(levels) < 2 or any(b <= a for a, b in zip(levels, levels[1:])):
        raise ParameterError(f"levels must be at least two increasing element counts, got {levels!r}")
    rows: list[dict] = []
    for k, n in enumerate(levels):
        if progress is not None:
            progress(k, n)
        row = level_row(experiment(n))
        if rows:
            row.update(compare_levels(rows[-1], row, time_tolerance, value_tolerance))
        rows.append(row)
    last = rows[-1]
    converged = bool(last["ok"])
    verdict = (f"converged: {rows[-2]['n_elements']} and {last['n_elements']} elements give "
               f"{last['n_fragments']} pieces" + (
                   f", crack times within {100 * last['max_time_change']:.1f} %" if last["max_time_change"] is not None else ""))
    if not converged:
        reasons = []
        if not last["same_count"]:
            reasons.append(f"{rows[-2]['n_fragments']} pieces at {rows[-2]['n_elements']} elements, "
                           f"{last['n_fragments']} at {last['n_elements']}")
        elif last["max_time_change"] is not None and last["max_time_change"] > time_tolerance:
            reasons.append(f"crack times change by {100 * last['max_time_change']:.1f} % (tolerance "
                           f"{100 * time_tolerance:g} %)")
        for key in ("kappa_c_change", "C_change"):
            if last[key] is not None and last[key] > value_tolerance:
                reasons.append(f"{key.split('_change')[0]} changes by {100 * last[key]:.2f} %")
        verdict = "not converged: " + "; ".join(reasons or ["outcomes differ"])
    return ConvergenceReport(rows, converged, verdict,
                             {"time_tolerance": time_tolerance, "value_tolerance": value_tolerance,
                              **(settings or {})})


def converge_cascade(material, twist: float = 0.0, *, end_distance: float | None = None,
                     critical_stress: float | None = None, min_fragment_length: float | None = None,
                     levels: list[int] | None = None, fracture_model=None, criterion: str = "paper",
                     progress=None, **options) -> ConvergenceReport:
    """The twist-then-bend experiment (replay at end_distance [m] or predict with critical_stress
    [Pa]) at a ladder of meshes (default: the auto mesh / 4, / 2, x 1, x 2), dt chosen at each."""
    import warnings

    from ..solvers.cascade import check_run_size, min_fragment_length_of, predict, replay
    from ..model.fracture import fracture_model as make_model
    from ..rods.base import rod_model
    from ..rods.der.resolution import ResolutionWarning, auto_elements

    if end_distance is not None and critical_stress is not None:
        raise ParameterError("give end_distance (replay) or critical_stress (predict), not both")
    model = make_model(fracture_model)
    lam = min_fragment_length_of(material, min_fragment_length)
    if levels is None:
        base = auto_elements(material, lam, model)
        levels = sorted({max(10, 2 * round(base / 8)), max(10, 2 * round(base / 4)), base, 2 * base})

    rods = rod_model(options.get("rod_model"))
    for n in levels:  # every level planned before the first runs (resources.check_plan)
        check_run_size(rods.resolve(material, lam, n, None, model, warn=False), options, material, model, lam)

    def experiment(n: int):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResolutionWarning)
            if end_distance is not None:
                return replay(material, end_distance, twist, min_fragment_length=lam, n_elements=n,
                              fracture_model=model, criterion=criterion, **options)
            return predict(material, twist, critical_stress=critical_stress, min_fragment_length=lam,
                           n_elements=n, fracture_model=model, criterion=criterion, **options)

    return converge(experiment, levels, progress=progress,
                    settings=dict(twist_rad=twist, end_distance_m=end_distance,
                                  critical_stress_pa=critical_stress, min_fragment_length_m=lam,
                                  rod_model=rods.name, **model.summary(material)))


def plot_convergence(report: ConvergenceReport):
    """Figure: crack times and fragment count against the number of elements, the verdict above."""
    import textwrap

    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator, NullLocator

    fig, (ax_t, ax_n) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    n = np.array([r["n_elements"] for r in report.rows])
    depth = max((len(r["crack_times_s"]) for r in report.rows), default=0)
    for k in range(1, depth):
        times = [r["crack_times_s"][k] * 1e6 if len(r["crack_times_s"]) > k else np.nan for r in report.rows]
        ax_t.plot(n, times, "o-", label=f"crack {k + 1}")
    ax_n.plot(n, [r["n_fragments"] for r in report.rows], "s-", color="k")
    for ax in (ax_t, ax_n):
        ax.set_xscale("log")
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xticks(n, [str(v) for v in n])
        ax.set_xlabel("elements N")
    ax_t.set_ylabel("crack time (us)")
    ax_t.set_title("crack times (the first is at t = 0)", fontsize=10)
    if depth > 1:
        ax_t.legend(fontsize=8)
    ax_n.set_ylabel("pieces")
    ax_n.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax_n.set_title("fragment count", fontsize=10)
    model = report.settings.get("fracture_model", "")
    fig.suptitle(textwrap.fill(f"{model} model: {report.verdict}", 90), fontsize=10)
    return fig


__all__ = ["ConvergenceReport", "compare_levels", "converge", "converge_cascade", "level_row",
           "plot_convergence"]
