"""The commands of many experiments: `rodbreak sweep` (any protocol over a grid or an ensemble),
`phase-diagram`, `quench` and `reproduce` (the paper's figures); all resumable in their folder."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..units import UserError, parse_quantity, parse_range
from .output import emit
from .settings import load_config

Opt = typer.Option


def sweep(
    config: Path = typer.Argument(..., help="TOML sweep: protocol, samples, seed and the tables grid, fixed, distributions"),
    out: Path = Opt(..., "--out", help="output folder (rerun the same command to resume)"),
    workers: Optional[int] = Opt(None, help="local worker processes (default: all cores)"),
    scheduler: Optional[str] = Opt(None, help="Dask scheduler address, e.g. tcp://host:8786"),
    retry_errors: bool = Opt(False, "--retry-errors", help="run the points recorded as errors again (finished points are kept)"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """Any protocol over a grid and/or seeded ensemble, resumable; results.csv/parquet in --out.

    The whole config is checked before any point runs (bad input: exit code 2).
    Points that failed give exit code 1, the table written: --retry-errors runs just those again.
    Ctrl-C (exit code 130) keeps the finished points: rerun the same command to resume."""
    from ..sweep import run_sweep, saved_points
    from ..sweep.config import sweep_points

    try:
        points = sweep_points(load_config(config))
        table = run_sweep("rodbreak.protocols:run_point", points, out, workers=workers,
                          scheduler=scheduler, progress=not as_json, retry_errors=retry_errors)
    except KeyboardInterrupt:
        done, total = saved_points(out)
        typer.echo(f"rodbreak: interrupted: {done} of {total} points are saved in {out}; rerun the same "
                   "command to resume" if total else "rodbreak: interrupted before any point ran", err=True)
        raise SystemExit(130) from None
    emit(sweep_summary(table, out), as_json, "rodbreak sweep")
    failed = table.loc[table["status"] == "error", "error"]
    if len(failed):
        first = (str(failed.iloc[0]).strip().splitlines() or ["unknown error"])[0]
        first = first if len(first) <= 200 else first[:197] + "..."
        typer.echo(f"rodbreak: {len(failed)} of {len(table)} points failed (first: {first}); "
                   f"rerun with --retry-errors to run them again (table: {out / 'results.csv'})", err=True)
        raise SystemExit(1)


def sweep_summary(table, out: Path) -> dict:
    """What `rodbreak sweep` reports of its table: points, ok, errors, the table's path, mean fragments."""
    ok = table["status"] == "ok"
    return {"points": len(table), "ok": int(ok.sum()), "errors": int((table["status"] == "error").sum()),
            "table": str(out / "results.csv"),
            "mean_fragments": float(table.loc[ok, "n_fragments"].mean()) if ok.any() else None}


def phase_diagram(
    out: Path = Opt(..., "--out", help="output folder (rerun to resume)"),
    twist: str = Opt("0deg:345deg:8", help="twists: 'start:stop:count' or a comma list"),
    end_distance: str = Opt("16.5cm:23.5cm:8", help="end distances at fracture"),
    min_fragment_length: str = Opt("3cm", help="minimum fragment length"),
    samples: int = Opt(1, help="samples per grid point (with --strength-disorder)"),
    strength_disorder: float = Opt(0.0, help="relative spread of sigma_c along each rod"),
    seed: int = Opt(1), material: str = Opt("spaghetti"),
    fracture_model: str = Opt("dynamic", help="'dynamic' (converged mesh) or 'paper' (50 elements)"),
    workers: Optional[int] = Opt(None), scheduler: Optional[str] = Opt(None),
    as_json: bool = Opt(False, "--json"),
) -> None:
    """Fragment number over (twist, kappa_c) with the Eq. 3 curve and the Eq. 7 line (Fig. 1e)."""
    from ..reproduce import phase_diagram_experiment

    summary = phase_diagram_experiment(
        out, parse_range(twist, "angle", "--twist"), parse_range(end_distance, "length", "--end-distance"),
        min_fragment_length=parse_quantity(min_fragment_length, "length", "--min-fragment-length"),
        samples=at_least_one("--samples", samples), strength_disorder=strength_disorder, seed=seed,
        material=material, workers=workers, scheduler=scheduler, progress=not as_json,
        fracture_model=fracture_model)
    emit(summary, as_json, "rodbreak phase-diagram")


def quench(
    out: Path = Opt(..., "--out", help="output folder (rerun to resume)"),
    speeds: str = Opt("1mm/s,3mm/s,10mm/s,30mm/s,100mm/s,500mm/s", help="quench speeds"),
    samples: int = Opt(2, help="samples per speed"),
    strength_disorder: float = Opt(0.02, help="relative spread of sigma_c along each rod"),
    seed: int = Opt(3), material: str = Opt("spaghetti"),
    fracture_model: str = Opt("dynamic", help="'dynamic' (converged mesh) or 'paper' (50 elements)"),
    workers: Optional[int] = Opt(None), scheduler: Optional[str] = Opt(None),
    as_json: bool = Opt(False, "--json"),
) -> None:
    """Quench scaling: smallest fragment and fragment number against speed with power-law fits
    (Fig. 2d,e); lambda(v) is the model's input, N(v) its prediction."""
    from ..reproduce import quench_experiment

    summary = quench_experiment(out, parse_range(speeds, "speed", "--speeds"),
                                samples=at_least_one("--samples", samples),
                                strength_disorder=strength_disorder, seed=seed, material=material,
                                workers=workers, scheduler=scheduler, progress=not as_json,
                                fracture_model=fracture_model)
    emit(summary, as_json, "rodbreak quench")


def reproduce(
    out: Path = Opt(Path("rodbreak-paper"), "--out", help="output folder (rerun to resume)"),
    full: bool = Opt(False, "--full", help="the paper's sample sizes (long) instead of the quick set"),
    workers: Optional[int] = Opt(None), scheduler: Optional[str] = Opt(None),
    as_json: bool = Opt(False, "--json"),
) -> None:
    """The paper's figures: phase diagram, critical ellipse, cascades and movies, quench scaling."""
    from ..reproduce import reproduce as run_all

    report = run_all(out, full=full, workers=workers, scheduler=scheduler, progress=not as_json)
    if as_json:
        emit(report, True, "")
        return
    for name in ("phase_diagram", "critical_ellipse", "quench"):
        emit({k: v for k, v in report[name].items() if k != "files"}, False, name.replace("_", " "))
    for cascade in report["cascades"]:
        paper = cascade["paper_model"]
        typer.echo(f"cascade at {cascade['twist_deg']:g} deg: {cascade['n_fragments']} fragments, "
                   f"C = {cascade['C']:.3f} ({cascade['n_elements']} elements; the paper model at "
                   f"{paper['n_elements']} elements: {paper['n_fragments']} fragments, C = {paper['C']:.3f})")
    for name in ("phase_diagram", "quench"):
        emit({k: v for k, v in report["paper_model"][name].items() if k != "files"}, False,
             f"{name.replace('_', ' ')}, paper model")
    typer.echo(f"figures, movies, tables and report.json in {out}")


def at_least_one(name: str, value: int) -> int:
    """An integer option (a sample count) that must be >= 1 and at most sweep.MAX_POINTS."""
    from ..sweep import MAX_POINTS

    if value < 1:
        raise UserError(f"{name} must be an integer >= 1, got {value}")
    if value > MAX_POINTS:
        raise UserError(f"{name} must be at most {MAX_POINTS:,} (the limit of points per sweep), got {value:,}")
    return value
