"""The paper's experiments as resumable sweeps, and its figures: phase diagram (Fig. 1e), critical
ellipse from sector averages (Fig. 1f), cascades below and above the critical twist (Figs. 1b,d
and 3a,b) with movies, and the quench scaling (Fig. 2d,e).

Each experiment writes into its own folder: the sweep (resumable: rerun the same command to
finish an interrupted one), its table (CSV and Parquet), figures (PNG and PDF) and a summary.
Tables name every quantity with its SI unit (twist_rad, kappa_c_per_m, speed_m_s, ...). The
summaries returned keep the paths as made (under the folder given); summary.json and
report.json hold them relative to their own folder, so that a moved or copied folder still
reads. report.json also records the rodbreak version, its UTC creation time and the
comparisons of measured quantities with the paper's values (paper_comparisons).
"""

from __future__ import annotations

import json
import math
import os
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from . import analysis
from ..output import io
from ..model import theory
from ..errors import ParameterError, require_nonnegative
from ..model.material import preset
from ..solvers.resources import CASCADE_WINDOW
from ..model.theory import REFERENCE_SPEED
from ..output.plots import (agreement_caption, plot_cascade_history, plot_cascade_snapshots,
                            plot_critical_ellipse, plot_phase_diagram, plot_quench_scaling, save_figure)
from .sweep import check_where, ensemble_points, grid_points, run_sweep
from ..output.io.tables import with_units
from .sweep.store import file_table

TASK = "rodbreak.experiments.protocols:run_point"
#: twists of the cascade figures: Feynman's regime and supercritical twist (paper Fig. 1b,d)
CASCADE_TWISTS_DEG = (0.0, 300.0)

QUICK = {"phase_twists_deg": np.linspace(0, 345, 8), "phase_end_distances": np.linspace(0.165, 0.235, 8),
         "phase_samples": 1, "ellipse_twists_deg": np.linspace(0, 300, 7), "ellipse_samples": 3,
         "quench_speeds": [1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 5e-1], "quench_samples": 2,
         "movie_frames": 60}
FULL = {"phase_twists_deg": np.linspace(0, 355, 20), "phase_end_distances": np.linspace(0.16, 0.235, 20),
        "phase_samples": 3, "ellipse_twists_deg": np.linspace(0, 300, 13), "ellipse_samples": 8,
        "quench_speeds": list(np.geomspace(1e-3, 0.5, 12)), "quench_samples": 20,
        "movie_frames": None}


#: keys of a summary whose values are paths (a path or a list of paths)
PATH_KEYS = ("table", "files")

#: units of the columns of the tables the experiments write (analysis' column names)
BIN_UNITS = {f"{axis}_{edge}": unit for axis, unit in (("twist", "rad"), ("kappa", "1/m"))
             for edge in ("lo", "hi", "mid")}
SECTOR_UNITS = {"angle_lo": "rad", "angle_hi": "rad",
                **{f"{name}_{stat}": unit for name, unit in (("twist_stress", "Pa"), ("bending_stress", "Pa"),
                                                             ("stress", "Pa"), ("twist", "rad"), ("kappa", "1/m"))
                   for stat in ("mean", "std")}}


def _count(value) -> int:
    """Number of entries of a list column's value (a list, or its JSON text in a CSV table)."""
    if isinstance(value, str):
        value = json.loads(value)
    return len(value) if isinstance(value, (list, tuple)) else 0


def _ok(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of a sweep table whose point ran without error, with the column names of its files
    (units in the names: twist_rad, end_distance_m, speed_m_s, ...)."""
    table = file_table(table)
    return table[table["status"] == "ok"].copy()


def _relative(value, folder: Path):
    """A path (or a list of paths, None kept) relative to folder, in POSIX form."""
    if value is None:
        return None
    if isinstance(value, (list, tuple)):
        return [_relative(v, folder) for v in value]
    return Path(os.path.relpath(Path(value).resolve(), Path(folder).resolve())).as_posix()


def relative_paths(summary, folder):
    """A copy of a summary (nested dicts and lists) with the paths under PATH_KEYS relative to folder."""
    if isinstance(summary, dict):
        return {key: _relative(value, folder) if key in PATH_KEYS else relative_paths(value, folder)
                for key, value in summary.items()}
    if isinstance(summary, list):
        return [relative_paths(value, folder) for value in summary]
    return summary


def _write_summary(folder: Path, summary: dict) -> Path:
    """summary.json of an experiment (atomic), its paths relative to folder."""
    path = Path(folder) / "summary.json"
    return io.dump_json(relative_paths({**summary, "files": [*summary.get("files", []), str(path)]}, folder), path)


def model_axes(fracture_model: str) -> dict:
    """Sweep axes of a fracture model: 'dynamic' at its automatic (converged) mesh, or 'paper'
    at the paper's 50 elements."""
    if fracture_model not in ("dynamic", "paper"):
        raise ParameterError(f"fracture_model must be 'dynamic' or 'paper', got {fracture_model!r}")
    return {"fracture_model": [fracture_model], **({"n_elements": [50]} if fracture_model == "paper" else {})}


def require_results(table: pd.DataFrame, have: int, need: int, what: str, folder: Path) -> None:
    """ParameterError, after the sweep, where its results hold fewer than need of what an analysis
    needs (have of them): the count, the first point error and where the table is (the points are kept)."""
    if have >= need:
        return
    errors = table.loc[table["status"] == "error", "error"]
    failed = (f"; {len(errors)} of {len(table)} points failed (first: "
              f"{(str(errors.iloc[0]).strip().splitlines() or ['unknown error'])[0][:200]})" if len(errors) else "")
    raise ParameterError(f"{what}: {have} of the {need} needed{failed}; the table is in "
                         f"{Path(folder) / 'sweep' / 'results.csv'}")


def point_bytes(points: list[dict], where: str) -> float:
    """The most memory one of the points needs [bytes], each distinct one checked as run_point
    reads it (sweep.config.validate_points): ParameterError naming where and the first bad point."""
    from .sweep.config import validate_points

    varying = [name for name in points[0] if name not in ("index", "seed")
               and len({json.dumps(p.get(name), default=str) for p in points}) > 1]
    return validate_points(points, varying, where, ParameterError)


def phase_diagram_points(twists, end_distances, *, min_fragment_length: float = 0.03, samples: int = 1,
                         strength_disorder: float = 0.0, seed: int = 1, material: str = "spaghetti",
                         fracture_model: str = "dynamic", cascade_window: float = CASCADE_WINDOW) -> list[dict]:
    """The points of phase_diagram_experiment (twists [rad] x end distances [m], samples with their
    seeds where there are several or strength disorder; the experiment checks them before any runs:
    point_bytes); the cascade window [s] a setting of the points where it is not the default (whose points are
    those of earlier versions, which counted the same 2 ms after the crack at t = 0)."""
    require_nonnegative("strength_disorder", strength_disorder)
    window = {} if cascade_window == CASCADE_WINDOW else {"cascade_window": [float(cascade_window)]}
    points = grid_points(protocol=["twist"], material=[material], twist=list(map(float, twists)),
                         end_distance=list(map(float, end_distances)),
                         min_fragment_length=[float(min_fragment_length)],
                         **model_axes(fracture_model), **window)
    if samples > 1 or strength_disorder > 0:
        points = ensemble_points(points, samples, seed,
                                 {"strength_disorder": ("fixed", float(strength_disorder))})
    return points


def quench_points(speeds, *, samples: int = 2, strength_disorder: float = 0.02, seed: int = 3,
                  material: str = "spaghetti", fracture_model: str = "dynamic",
                  cascade_window: float = CASCADE_WINDOW) -> list[dict]:
    """The points of quench_experiment (speeds [m/s], at least 3 different, x samples with their
    seeds; the cascade window [s] a setting of every point, so that a sweep of the quench before
    the window, which counted cracks up to 77 ms after the first, is not resumed into one; the
    experiment checks them before any runs: point_bytes)."""
    speeds = [float(v) for v in speeds]
    if len(set(speeds)) < 3:
        raise ParameterError(f"speeds must hold at least 3 different speeds for the power-law fits, "
                             f"got {len(set(speeds))}")
    require_nonnegative("strength_disorder", strength_disorder)
    points = ensemble_points(grid_points(protocol=["quench"], material=[material], speed=speeds,
                                         cascade_window=[float(cascade_window)],
                                         **model_axes(fracture_model)), samples, seed,
                             {"strength_disorder": ("fixed", float(strength_disorder))})
    return points


def phase_diagram_experiment(folder, twists, end_distances, *, min_fragment_length: float = 0.03,
                             samples: int = 1, strength_disorder: float = 0.0, seed: int = 1,
                             material: str = "spaghetti", workers: int | None = None,
                             scheduler=None, progress: bool = True,
                             fracture_model: str = "dynamic", cascade_window: float = CASCADE_WINDOW) -> dict:
    """Replayed twist-then-bend cascades over a (twist [rad], end distance [m]) grid: the phase
    diagram of fragment number over (Tw, kappa_c) with the Eq. 3 curve and the Eq. 7 line drawn
    with C measured in the same sweep (paper Fig. 1e)."""
    folder = Path(folder)
    points = phase_diagram_points(twists, end_distances, min_fragment_length=min_fragment_length,
                                  samples=samples, strength_disorder=strength_disorder, seed=seed,
                                  material=material, fracture_model=fracture_model,
                                  cascade_window=cascade_window)
    workers = check_where(workers, scheduler, point_bytes(points, "phase diagram"))
    table = run_sweep(TASK, points, folder / "sweep", workers=workers, scheduler=scheduler,
                      progress=progress)
    ok = _ok(table)
    require_results(table, int(ok["C"].notna().sum()) if "C" in ok else 0, 1,
                    "phase diagram: points with a measured C", folder)
    mat = preset(material)
    C = analysis.estimate_C(ok)
    line_twist = np.linspace(0.0, theory.yield_twist(mat) * (1 - 1e-9), 200)
    critical = theory.critical_curve(line_twist, mat)
    binary = theory.binary_curvature_limit(line_twist, mat, C.value)
    predicted = ok["kappa_c_per_m"] < theory.binary_curvature_limit(ok["twist_rad"], mat, C.value)
    agreement = float((predicted == (ok["n_fragments"] == 2)).mean())
    fig = plot_phase_diagram(np.degrees(ok["twist_rad"]), ok["kappa_c_per_m"], ok["n_fragments"],
                             critical_line=(np.degrees(line_twist), critical),
                             binary_line=(np.degrees(line_twist), binary), theory_agreement=agreement)
    files = [str(p) for p in save_figure(fig, folder / "phase_diagram")]
    bins = analysis.phase_diagram(ok, twist="twist_rad", kappa="kappa_c_per_m", fragments="n_fragments",
                                  twist_bins=min(8, len(twists)), kappa_bins=8)
    files.append(str(io.write_table(with_units(bins, BIN_UNITS), folder / "phase_diagram_bins.csv")))
    summary = {"fracture_model": fracture_model, "material": material, "points": len(table),
               "cascade_window_s": float(cascade_window), "errors": int(len(table) - len(ok)), "C": C.value, "C_stderr": C.stderr,
               "binary_onset_twist_deg": math.degrees(theory.binary_onset_twist(mat, C=C.value)),
               "theory_agreement": agreement, "theory_agreement_meaning": agreement_caption(agreement),
               "binary_fraction": float((ok["n_fragments"] == 2).mean()),
               "table": str(folder / "sweep" / "results.csv"), "files": files}
    summary["files"].append(str(_write_summary(folder, summary)))
    return summary


def critical_ellipse_experiment(folder, twists, *, samples: int = 3, sigma_c: float = 1.9e7,
                                sigma_c_spread: float = 0.05, min_fragment_length: float = 0.03,
                                seed: int = 2, material: str = "spaghetti",
                                workers: int | None = None, scheduler=None,
                                progress: bool = True) -> dict:
    """Predicted first fractures of rods whose sigma_c varies from sample to sample (normal,
    relative spread sigma_c_spread) over twists [rad]: sector averages in the stress plane and
    the fit of sigma_c to the Eq. 3 ellipse, to compare with the input (paper Fig. 1f)."""
    folder = Path(folder)
    mat = preset(material)
    limit = theory.yield_twist(mat, sigma_c * (1 - 3 * sigma_c_spread))
    if max(twists) >= limit:
        raise ParameterError(f"twists must stay below {math.degrees(limit):.4g} deg, where the weakest "
                             "sampled rods would yield in pure torsion")
    base = grid_points(protocol=["twist"], material=[material], twist=list(map(float, twists)),
                       min_fragment_length=[float(min_fragment_length)], duration=[2e-4])
    points = ensemble_points(base, samples, seed,
                             {"sigma_c": ("normal", float(sigma_c), float(sigma_c * sigma_c_spread))})
    workers = check_where(workers, scheduler, point_bytes(points, "critical ellipse"))
    table = run_sweep(TASK, points, folder / "sweep", workers=workers, scheduler=scheduler,
                      progress=progress)
    ok = _ok(table)
    sectors = analysis.sector_averages(ok["twist_rad"], ok["kappa_c_per_m"], mat)
    from ..model.fracture import CRITERIA

    fits = {name: analysis.fit_critical_stress(ok["twist_rad"], ok["kappa_c_per_m"], mat, criterion=name)
            for name in CRITERIA}
    files = [str(io.write_table(with_units(sectors, SECTOR_UNITS), folder / "sectors.csv"))]
    fig = _plot_ellipse(ok, sectors, mat, fits)
    files += [str(p) for p in save_figure(fig, folder / "critical_ellipse")]
    summary = {"points": len(table), "errors": int(len(table) - len(ok)), "sigma_c_input_pa": sigma_c,
               **{f"sigma_c_fit_{k}_pa": v.sigma_c for k, v in fits.items()},
               **{f"sigma_c_fit_{k}_stderr_pa": v.stderr for k, v in fits.items()}, "files": files}
    summary["files"].append(str(_write_summary(folder, summary)))
    return summary


def _plot_ellipse(ok: pd.DataFrame, sectors: pd.DataFrame, mat, fits: dict):
    """Fig. 1f: trials and sector means of kappa_c against the twist density Tw / L with the fitted
    Eq. 3, 4 and 5 curves (plots.plot_critical_ellipse)."""
    length = mat.length
    return plot_critical_ellipse(sectors["twist_mean"] / length, sectors["kappa_mean"], material=mat,
                                 sigma_c={name: fit.sigma_c for name, fit in fits.items()},
                                 twist_density_err=sectors["twist_std"] / length,
                                 curvature_err=sectors["kappa_std"],
                                 trials=(ok["twist_rad"] / length, ok["kappa_c_per_m"]),
                                 data_label="sector averages")


def quench_experiment(folder, speeds, *, samples: int = 2, strength_disorder: float = 0.02,
                      seed: int = 3, material: str = "spaghetti", workers: int | None = None,
                      scheduler=None, progress: bool = True, fracture_model: str = "dynamic",
                      cascade_window: float = CASCADE_WINDOW) -> dict:
    """Quenches at speeds [m/s] with lambda(v) = lambda0 (v / v0)^(-1/4), seeded strength disorder:
    smallest-fragment length and fragment number against v with power-law fits (Fig. 2d,e), the
    fragments those of the cracks within cascade_window [s] after each rod's first.
    lambda(v) is the model's input; N(v) and its exponent (paper: 1/4) are its prediction, and
    the mean N at the slowest speed is reported against the paper's "fewer than three" at 1 mm/s."""
    folder = Path(folder)
    points = quench_points(speeds, samples=samples, strength_disorder=strength_disorder, seed=seed,
                           material=material, fracture_model=fracture_model, cascade_window=cascade_window)
    workers = check_where(workers, scheduler, point_bytes(points, "quench"))
    table = run_sweep(TASK, points, folder / "sweep", workers=workers, scheduler=scheduler,
                      progress=progress)
    ok = _ok(table)
    ok["fragment_lengths_m"] = ok["fragment_lengths_m"].map(
        lambda v: json.loads(v) if isinstance(v, str) else v)
    lengths = analysis.smallest_fragment_by_speed(ok, speed="speed_m_s", lengths="fragment_lengths_m") \
        if len(ok) else pd.DataFrame({"speed_m_s": []})
    require_results(table, len(lengths), 3, "quench: speeds whose rods broke, for the power-law fits", folder)
    numbers = analysis.fragment_number_by_speed(ok, speed="speed_m_s", fragments="n_fragments")
    v = lengths["speed_m_s"].to_numpy()
    length_fit = analysis.fit_power_law(v, lengths["mean_smallest_length_m"], reference_x=REFERENCE_SPEED)
    number_fit = analysis.fit_power_law(numbers["speed_m_s"], numbers["mean_fragments"], reference_x=REFERENCE_SPEED)
    grid = np.geomspace(v.min(), v.max(), 50)
    fig = plot_quench_scaling(v, lengths["mean_smallest_length_m"], numbers["mean_fragments"],
                              length_err=lengths["sem_smallest_length_m"].fillna(0),
                              number_err=numbers["sem_fragments"].fillna(0),
                              length_fit=(grid, analysis.power_law(grid, length_fit.prefactor,
                                                                   length_fit.exponent, REFERENCE_SPEED)),
                              number_fit=(grid, analysis.power_law(grid, number_fit.prefactor,
                                                                   number_fit.exponent, REFERENCE_SPEED)))
    files = [str(p) for p in save_figure(fig, folder / "quench_scaling")]
    by_speed = lengths.rename(columns={"count": "broken_trials"}).merge(
        numbers.rename(columns={"count": "trials"}), on="speed_m_s")
    files.append(str(io.write_table(by_speed, folder / "quench_by_speed.csv")))
    slowest = numbers.loc[numbers["speed_m_s"].idxmin()]
    summary = {"fracture_model": fracture_model, "points": len(table), "errors": int(len(table) - len(ok)),
               "cascade_window_s": float(cascade_window),
               "late_fractures": int(ok["late_fractures_s"].map(_count).sum()) if "late_fractures_s" in ok else 0,
               "length_exponent": length_fit.exponent, "length_exponent_stderr": length_fit.exponent_stderr,
               "length_exponent_is_input": True,
               "number_exponent": number_fit.exponent, "number_exponent_stderr": number_fit.exponent_stderr,
               "number_exponent_paper": 0.25,
               "slowest_speed_m_s": float(slowest["speed_m_s"]),
               "mean_fragments_at_slowest": float(slowest["mean_fragments"]),
               "mean_fragments_at_slowest_paper": "fewer than 3 at 1 mm/s",
               "n_elements": sorted({int(n) for n in ok["n_elements"].dropna()}) if "n_elements" in ok else None,
               "files": files}
    summary["files"].append(str(_write_summary(folder, summary)))
    return summary


def cascade_figures(folder, *, twist_deg: float, material: str = "spaghetti",
                    min_fragment_length: float = 0.03, movie_frames: int | None = 60) -> dict:
    """One predicted cascade (sigma_c of the material) at the twist [deg] with the converged
    model: snapshots, history, trajectory (HDF5), movie (MP4 and GIF); the paper model's outcome
    at its 50 elements beside it (paper_model)."""
    from ..solvers.cascade import predict
    from ..output.movie import write_movie

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    result = predict(preset(material), math.radians(twist_deg),
                     min_fragment_length=min_fragment_length, stop_when_done=False, duration=1e-3)
    paper = predict(preset(material), math.radians(twist_deg), min_fragment_length=min_fragment_length,
                    duration=1e-3, fracture_model="paper", n_elements=50)
    stem = f"cascade_{twist_deg:g}deg"
    files = [str(p) for p in save_figure(plot_cascade_snapshots(result), folder / f"{stem}_snapshots")]
    files += [str(p) for p in save_figure(plot_cascade_history(result), folder / f"{stem}_history")]
    files.append(str(io.save_trajectory(result, folder / f"{stem}.h5")))
    for suffix in (".mp4", ".gif"):
        frames = None if movie_frames is None else min(movie_frames, len(result.times))
        files.append(str(write_movie(result, folder / f"{stem}{suffix}", frames=frames)))
    paper_summary = {k: paper.summary()[k] for k in ("n_fragments", "C", "n_elements", "dt_s")}
    paper_summary["crack_times_s"] = sorted(e.time for e in paper.events)
    return {"twist_deg": twist_deg, **result.summary(), "paper_model": paper_summary, "files": files}


#: the paper's values that report.json sets beside the measured ones, with where the paper gives them
PAPER_VALUES = {
    "C": (theory.PAPER_C, "paper: C = 1.5 'to one decimal place' from its Kirchhoff simulations "
                          "(text before Eq. 7; SI)"),
    "binary_onset_twist_deg": (250.0, "paper: binary fracture dominates above ~250 deg of twist "
                                      "(Fig. 1e caption and text, experiments); measured: Eq. 7 with "
                                      "the measured C meets the Eq. 3 critical curve"),
    "length_exponent": (-0.25, "paper: lambda ~ v^(-1/4) (Fig. 2d; scaling argument in the text); in "
                               "rodbreak lambda(v) = lambda0 (v / v0)^(-1/4) is the model's input"),
    "number_exponent": (0.25, "paper: N ~ v^(1/4) at small v (Fig. 2e; scaling argument in the text), "
                              "predicted here from the input lambda(v)"),
    "mean_fragments_at_slowest": (3.0, "paper: fewer than three pieces on average at v = 1 mm/s "
                                       "(Fig. 2 caption): an upper bound"),
}

#: the models report.json compares, and where their summaries are in the report
COMPARED_MODELS = (("dynamic", ()), ("paper", ("paper_model",)))


def _comparison(quantity: str, measured, measured_stderr, model: str, note: str) -> dict:
    """One entry of report.json's comparisons: quantity, measured, paper, note (and model, measured_stderr)."""
    paper, paper_note = PAPER_VALUES[quantity]
    return {"quantity": quantity, "measured": measured, "paper": paper,
            "note": f"{note}{'; ' if note else ''}{paper_note}", "model": model,
            "measured_stderr": measured_stderr}


def paper_comparisons(report: dict) -> list[dict]:
    """The measured quantities of a report beside the paper's values: C and the binary-onset twist
    [deg] of the phase diagrams (Fig. 1e), the quench exponents of lambda(v) and N(v) and the mean
    fragment number at the slowest speed (Fig. 2), for each model the report holds."""
    out = []
    for model, where in COMPARED_MODELS:
        part = report
        for key in where:
            part = part.get(key) or {}
        model_note = "the dynamic model at its converged mesh" if model == "dynamic" else \
            "the paper's instantaneous model at 50 elements"
        phase, quench = part.get("phase_diagram"), part.get("quench")
        if phase:
            out.append(_comparison("C", phase["C"], phase.get("C_stderr"), model,
                                   f"{model_note}; mean over the phase-diagram sweep"))
            eq7 = math.degrees(theory.binary_onset_twist(preset(phase.get("material", "spaghetti"))))
            out.append(_comparison("binary_onset_twist_deg", phase["binary_onset_twist_deg"], None, model,
                                   f"{model_note}; Eq. 7 with the paper's C = 1.5 (and the material's "
                                   f"sigma_c) would meet Eq. 3 at {eq7:.0f} deg"))
        if quench:
            for name in ("length_exponent", "number_exponent"):
                out.append(_comparison(name, quench[name], quench.get(f"{name}_stderr"), model,
                                       f"{model_note}; power-law fit over the quench speeds"))
            speed = quench["slowest_speed_m_s"]
            at = "" if math.isclose(speed, 1e-3) else f"; measured at {speed * 1e3:g} mm/s, not 1 mm/s"
            out.append(_comparison("mean_fragments_at_slowest", quench["mean_fragments_at_slowest"], None,
                                   model, f"{model_note}; mean over the slowest speed's samples{at}"))
    return out


def rodbreak_version() -> str:
    """The installed rodbreak's version (package metadata; the source's __version__ if not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rodbreak")
    except PackageNotFoundError:
        from .. import __version__

        return __version__


def write_report(out_dir, report: dict) -> Path:
    """Write out_dir/report.json (atomic): the report with rodbreak_version, created (UTC, ISO 8601)
    and comparisons (paper_comparisons) added (also to report), its paths relative to out_dir."""
    out = Path(out_dir)
    report.update(rodbreak_version=rodbreak_version(),
                  created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  comparisons=paper_comparisons(report))
    return io.dump_json(relative_paths(report, out), out / "report.json")


def reproduce(out_dir, *, full: bool = False, workers: int | None = None, scheduler=None,
              progress: bool = True) -> dict:
    """All of the paper's figures into out_dir (quick by default, a few minutes; full: the paper's
    sample sizes); rerunning resumes unfinished sweeps. Writes report.json (write_report) and
    returns the report, its paths as made and the path of report.json under 'report'."""
    out = Path(out_dir)
    check_where(workers, scheduler)  # before any folder is made
    out.mkdir(parents=True, exist_ok=True)
    size = FULL if full else QUICK
    common = dict(workers=workers, scheduler=scheduler, progress=progress)
    report = {"mode": "full" if full else "quick"}
    report["phase_diagram"] = phase_diagram_experiment(
        out / "phase_diagram", np.radians(size["phase_twists_deg"]), size["phase_end_distances"],
        samples=size["phase_samples"], strength_disorder=0.02 if full else 0.0, **common)
    report["critical_ellipse"] = critical_ellipse_experiment(
        out / "critical_ellipse", np.radians(size["ellipse_twists_deg"]),
        samples=size["ellipse_samples"], **common)
    report["cascades"] = [cascade_figures(out / "cascades", twist_deg=tw,
                                          movie_frames=size["movie_frames"]) for tw in CASCADE_TWISTS_DEG]
    report["quench"] = quench_experiment(out / "quench", size["quench_speeds"],
                                         samples=size["quench_samples"], **common)
    # the paper's instantaneous model at its 50 elements, beside the converged one
    paper = out / "paper_model"
    report["paper_model"] = {
        "phase_diagram": phase_diagram_experiment(
            paper / "phase_diagram", np.radians(size["phase_twists_deg"]), size["phase_end_distances"],
            samples=size["phase_samples"], strength_disorder=0.02 if full else 0.0,
            fracture_model="paper", **common),
        "quench": quench_experiment(paper / "quench", size["quench_speeds"],
                                    samples=size["quench_samples"], fracture_model="paper", **common)}
    report["report"] = str(write_report(out, report))
    from ..output.report_page import write_report_page
    report["page"] = str(write_report_page(out))
    return report
