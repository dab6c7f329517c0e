"""The commands of many experiments: `rodbreak sweep` (any protocol over a grid or an ensemble),
`phase-diagram`, `quench` and `reproduce` (the paper's figures); all resumable in their folder."""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..model.units import UserError, parse_quantity, parse_range, shown
from .output import emit
from .progress import SweepWatch, feedback_for, note_compiling
from .settings import CASCADE_SETTINGS, JSON_HELP, help_text, integer_parser, load_config, typed_default

Opt = typer.Option

#: --out of the commands that run sweeps
OUT_HELP = "output folder; rerun the same command to resume an interrupted run (finished points are kept)"
#: --workers of the commands that run sweeps
WORKERS_HELP = "local worker processes (1: in this process)"
#: --scheduler of the commands that run sweeps
SCHEDULER_HELP = ("Dask scheduler address to run the points on, e.g. tcp://host:8786 (needs "
                  "rodbreak[distributed]; --workers is then unused)")
#: the default of --scheduler
NO_SCHEDULER = "none: local processes"
#: --fracture-model of the commands that run sweeps
MODEL_HELP = CASCADE_SETTINGS["fracture-model"].help
#: --cascade-window of the commands that run sweeps
WINDOW_HELP = CASCADE_SETTINGS["cascade-window"].help


def sweep(
    ctx: typer.Context,
    config: Path = typer.Argument(..., metavar="CONFIG", show_default=False, help=help_text(
        "TOML file of the sweep: protocol (twist, quench or impact), samples (per grid point) and seed (each "
        "point's own seed derives from it and the point's index: a column of the table), and the tables "
        "[grid] (axes: lists or 'start:stop:count' ranges), [fixed] (one value each) and [distributions] "
        "(['normal', mean, sd], ['lognormal', median, sigma], ['uniform', low, high], ['weibull', scale, "
        "modulus] or ['fixed', value], drawn per sample; sigma and the modulus are plain numbers, and "
        "mean +- 5 sd must stay valid); values take units, e.g. twist = \"0deg:300deg:4\"")),
    out: str = Opt(..., "--out", metavar="DIR", help=help_text(OUT_HELP)),
    workers: Optional[int] = Opt(None, parser=integer_parser("--workers"), metavar="N",
                                 help=help_text(WORKERS_HELP, "all cores, as many as fit in memory")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    retry_errors: bool = Opt(False, "--retry-errors", metavar="", help=help_text(
        "run the points recorded as errors again (finished points are kept)")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """Any protocol over a grid and/or seeded ensemble, resumable; results.csv/parquet in --out.

    The whole config is checked before any point runs (bad input: exit code 2).
    Points that failed give exit code 1, the table written: --retry-errors runs just those again.
    Ctrl-C (exit code 130) or SIGTERM (143) keeps the finished points: rerun the same command to resume."""
    from ..studies.sweep import run_sweep
    from ..studies.sweep.config import sweep_plan

    folder = output_folder(out)
    points, point_bytes = sweep_plan(load_config(config))
    workers = check_where_options(workers, scheduler, point_bytes)
    with saved_on_stop(folder), feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, scheduler)
        feedback.watch(SweepWatch(feedback, folder, "sweep"))
        table = run_sweep("rodbreak.experiments.protocols:run_point", points, folder, workers=workers,
                          scheduler=scheduler, progress=False, retry_errors=retry_errors)
    emit(sweep_summary(table, folder), as_json, "rodbreak sweep")
    failed = table.loc[table["status"] == "error", "error"]
    if len(failed):
        first = (str(failed.iloc[0]).strip().splitlines() or ["unknown error"])[0]
        first = first if len(first) <= 200 else first[:197] + "..."
        typer.echo(f"rodbreak: {len(failed)} of {len(table)} points failed (first: {first}); "
                   f"rerun with --retry-errors to run them again (table: {folder / 'results.csv'})", err=True)
        raise SystemExit(1)


def output_folder(text: str, option: str = "--out") -> Path:
    """The folder an --out option names; UserError for an empty or blank one (a Path of '' is the
    current directory, which the user did not name)."""
    if not text.strip():
        raise UserError(f"{option} must name a folder, got {shown(text)}; give '.' for the current directory")
    folder = Path(text)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"{option} {text} is a file, not a folder: give a new folder, or the one of an earlier "
                        "run to resume it")
    return folder


def check_where_options(workers: int | None, scheduler: str | None, point_bytes: float = 0.0) -> int | None:
    """--workers (an integer >= 1, as many as fit with points of point_bytes each) and --scheduler
    (a Dask address that answers), checked before any output or folder: the workers to run
    (sweep.check_where)."""
    from ..studies.sweep import check_where
    from ..studies.sweep.cluster import SchedulerError

    if workers is not None and workers < 1:
        raise UserError(f"--workers must be an integer >= 1 (1: in this process; default: all cores), got {workers}")
    try:
        return check_where(workers, scheduler, point_bytes, "--workers")
    except SchedulerError as err:  # a wrong address, or one that does not answer
        message = str(err)
        raise UserError("--scheduler" + message[len("scheduler"):] if message.startswith("scheduler ")
                        else f"--scheduler: {message}") from None


def saved_on_stop(out: Path, patterns: Sequence[str] = (".",)) -> AbstractContextManager[None]:
    """The block of a study whose sweeps (in the folders under out that patterns name) keep their
    finished points: Ctrl-C or SIGTERM there ends the command with one line saying how many are saved
    (stopping.saved_on_interrupt, stopping.sweeps_saved)."""
    from .stopping import saved_on_interrupt, sweeps_saved

    return saved_on_interrupt(sweeps_saved(out, patterns))


def option_checks(base: dict, options: Sequence[tuple[str, str, Sequence]]) -> None:
    """Each option's values (the option as typed, the point setting it sets, its values in SI)
    checked as a sweep point reads them (protocols.validate_point) on base with the values of the
    options checked before it, before any folder or point: UserError naming the option."""
    from ..experiments.protocols import validate_point

    known = dict(base)
    for option, setting, values in options:
        if not values:
            raise UserError(f"{option} must hold at least one value, got none")
        for value in values:
            try:
                validate_point({**known, setting: value})
            except ParameterError as exc:
                message = str(exc)
                named = f"{setting} ({option})"  # the library names the option itself: not twice
                raise UserError(option + message[len(named):] if message.startswith(named)
                                else f"{option}: {message}") from None
        known[setting] = values[0]


def model_option(fracture_model: str) -> dict:
    """The sweep axes of --fracture-model (reproduce.model_axes), one value each; UserError naming it."""
    from ..studies.reproduce import model_axes

    try:
        return {name: values[0] for name, values in model_axes(fracture_model).items()}
    except ParameterError:
        raise UserError(f"--fracture-model must be 'dynamic' or 'paper', got {shown(fracture_model)}") from None


def seed_option(seed: int) -> int:
    """--seed: an integer >= 0."""
    if seed < 0:
        raise UserError(f"--seed must be an integer >= 0, got {seed}")
    return seed


def sweep_summary(table, out: Path) -> dict:
    """What `rodbreak sweep` reports of its table: points, ok, errors, the table's path, mean fragments."""
    ok = table["status"] == "ok"
    return {"points": len(table), "ok": int(ok.sum()), "errors": int((table["status"] == "error").sum()),
            "table": str(out / "results.csv"),
            "mean_fragments": float(table.loc[ok, "n_fragments"].mean()) if ok.any() else None}


def phase_diagram(
    ctx: typer.Context,
    out: str = Opt(..., "--out", metavar="DIR", help=help_text(OUT_HELP)),
    twist: str = Opt("0deg:345deg:8", metavar="ANGLES", help=help_text(
        "twists Tw of the grid: 'start:stop:count' or a comma list, e.g. 0deg,300deg")),
    end_distance: str = Opt("16.5cm:23.5cm:8", metavar="LENGTHS", help=help_text(
        "end-to-end distances D at fracture of the grid: 'start:stop:count' or a comma list, e.g. 19cm,23cm")),
    min_fragment_length: str = Opt("3cm", metavar="LENGTH", help=help_text(
        "minimum fragment length lambda, e.g. 3cm")),
    samples: int = Opt(1, parser=integer_parser("--samples"), metavar="N",
                       help=help_text("samples per grid point (with --strength-disorder)")),
    strength_disorder: str = Opt("0", metavar="RATIO", help=help_text(
        "relative spread of sigma_c along each rod, e.g. 2percent or 0.02")),
    cascade_window: str = Opt(typed_default("cascade-window"), metavar="TIME", help=help_text(WINDOW_HELP)),
    seed: int = Opt(1, parser=integer_parser("--seed"), metavar="SEED",
                    help=help_text("random seed of the samples' disorder")),
    material: str = Opt(typed_default("material"), metavar="NAME", help=help_text("material preset")),
    fracture_model: str = Opt(typed_default("fracture-model"), metavar="MODEL", help=help_text(MODEL_HELP)),
    workers: Optional[int] = Opt(None, parser=integer_parser("--workers"), metavar="N",
                                 help=help_text(WORKERS_HELP, "all cores, as many as fit in memory")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """Fragment number over (twist, kappa_c) with the Eq. 3 curve and the Eq. 7 line (Fig. 1e)."""
    from ..studies.reproduce import phase_diagram_experiment

    folder = output_folder(out)
    twists = parse_range(twist, "angle", "--twist")
    end_distances = parse_range(end_distance, "length", "--end-distance")
    lam = parse_quantity(min_fragment_length, "length", "--min-fragment-length")
    spread = parse_quantity(strength_disorder, "dimensionless", "--strength-disorder")
    window = parse_quantity(cascade_window, "time", "--cascade-window")
    option_checks({"protocol": "twist", **model_option(fracture_model)}, [
        ("--material", "material", [material]), ("--min-fragment-length", "min_fragment_length", [lam]),
        ("--twist", "twist", twists), ("--end-distance", "end_distance", end_distances),
        ("--strength-disorder", "strength_disorder", [spread]), ("--cascade-window", "cascade_window", [window])])
    samples, seed = at_least_one("--samples", samples), seed_option(seed)
    workers = check_where_options(workers, scheduler)
    with saved_on_stop(folder, ("sweep",)), feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, scheduler)
        feedback.watch(SweepWatch(feedback, folder, "phase diagram", ("sweep",)))
        summary = phase_diagram_experiment(
            folder, twists, end_distances, min_fragment_length=lam, samples=samples,
            strength_disorder=spread, seed=seed, material=material, workers=workers, scheduler=scheduler,
            progress=False, fracture_model=fracture_model, cascade_window=window)
    emit(summary, as_json, "rodbreak phase-diagram")


def quench(
    ctx: typer.Context,
    out: str = Opt(..., "--out", metavar="DIR", help=help_text(OUT_HELP)),
    speeds: str = Opt("1mm/s,3mm/s,10mm/s,30mm/s,100mm/s,500mm/s", metavar="SPEEDS", help=help_text(
        "quench speeds v, at least 3 different: a comma list or 'start:stop:count', e.g. 1mm/s,30mm/s,0.5m/s")),
    samples: int = Opt(2, parser=integer_parser("--samples"), metavar="N", help=help_text("samples per speed")),
    strength_disorder: str = Opt("0.02", metavar="RATIO", help=help_text(
        "relative spread of sigma_c along each rod, e.g. 2percent or 0.02")),
    cascade_window: str = Opt(typed_default("cascade-window"), metavar="TIME", help=help_text(WINDOW_HELP)),
    seed: int = Opt(3, parser=integer_parser("--seed"), metavar="SEED",
                    help=help_text("random seed of the samples' disorder")),
    material: str = Opt(typed_default("material"), metavar="NAME", help=help_text("material preset")),
    fracture_model: str = Opt(typed_default("fracture-model"), metavar="MODEL", help=help_text(MODEL_HELP)),
    workers: Optional[int] = Opt(None, parser=integer_parser("--workers"), metavar="N",
                                 help=help_text(WORKERS_HELP, "all cores, as many as fit in memory")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    movie: bool = Opt(False, "--movie", metavar="", help=help_text(
        "also film a quench at the slowest and the fastest speed (MP4 in --out, as the paper's Movies 3 and 4)")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """Quench scaling: smallest fragment and fragment number against speed with power-law fits
    (Fig. 2d,e); lambda(v) is the model's input, N(v) its prediction."""
    from ..studies.reproduce import quench_experiment

    folder = output_folder(out)
    velocities = parse_range(speeds, "speed", "--speeds")
    spread = parse_quantity(strength_disorder, "dimensionless", "--strength-disorder")
    window = parse_quantity(cascade_window, "time", "--cascade-window")
    option_checks({"protocol": "quench", **model_option(fracture_model)}, [
        ("--speeds", "speed", velocities), ("--material", "material", [material]),
        ("--strength-disorder", "strength_disorder", [spread]), ("--cascade-window", "cascade_window", [window])])
    if len(set(velocities)) < 3:
        raise UserError(f"--speeds must hold at least 3 different speeds for the power-law fits, "
                        f"got {len(set(velocities))}: {speeds}")
    samples, seed = at_least_one("--samples", samples), seed_option(seed)
    workers = check_where_options(workers, scheduler)
    with saved_on_stop(folder, ("sweep",)), feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, scheduler)
        feedback.watch(SweepWatch(feedback, folder, "quench", ("sweep",)))
        summary = quench_experiment(folder, velocities, samples=samples, strength_disorder=spread, seed=seed,
                                    material=material, workers=workers, scheduler=scheduler, progress=False,
                                    fracture_model=fracture_model, cascade_window=window)
        if movie:
            summary["movies"] = quench_movies(folder, (min(velocities), max(velocities)), material,
                                              fracture_model, feedback)
    emit(summary, as_json, "rodbreak quench")


def quench_movies(out: Path, speeds, material: str, fracture_model: str, feedback) -> list[str]:
    """One quench per speed [m/s] filmed into out/quench_<v>mm_s.mp4 (paper model: its 50 elements)."""
    from ..model.material import preset
    from ..output.movie import write_movie
    from ..experiments.protocols import Quench

    n_elements = 50 if fracture_model == "paper" else "auto"
    files = []
    for speed in speeds:
        feedback.stage(f"quench movie at {speed * 1e3:g} mm/s")
        result = Quench(preset(material), speed=float(speed), fracture_model=fracture_model,
                        n_elements=n_elements, cascade={"sample_interval": 2e-6}).run()
        path = Path(out) / f"quench_{speed * 1e3:g}mm_s.mp4"
        write_movie(result, path)
        files.append(str(path))
    return files


def reproduce(
    ctx: typer.Context,
    out: str = Opt("rodbreak-paper", "--out", metavar="DIR", help=help_text(OUT_HELP)),
    full: bool = Opt(False, "--full", metavar="", help=help_text(
        "the paper's sample sizes (long) instead of the quick set (a few minutes)")),
    workers: Optional[int] = Opt(None, parser=integer_parser("--workers"), metavar="N",
                                 help=help_text(WORKERS_HELP, "all cores, as many as fit in memory")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """The paper's figures: phase diagram, critical ellipse, cascades and movies, quench scaling."""
    from ..studies.reproduce import reproduce as run_all

    folder = output_folder(out)
    workers = check_where_options(workers, scheduler)
    sweeps = ("*/sweep", "*/*/sweep")
    with saved_on_stop(folder, sweeps), feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, scheduler)
        feedback.stage(f"reproduce: the paper's figures, {'full' if full else 'quick'} set")
        feedback.watch(SweepWatch(feedback, folder, "reproduce", sweeps, every=False))
        report = run_all(folder, full=full, workers=workers, scheduler=scheduler, progress=False)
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
    typer.echo(f"figures, movies, tables and report.json in {folder}")


def at_least_one(name: str, value: int) -> int:
    """An integer option (a sample count) that must be >= 1 and at most sweep.MAX_POINTS."""
    from ..studies.sweep import MAX_POINTS

    if value < 1:
        raise UserError(f"{name} must be an integer >= 1, got {value}")
    if value > MAX_POINTS:
        raise UserError(f"{name} must be at most {MAX_POINTS:,} (the limit of points per sweep), got {value:,}")
    return value
