"""The commands of one experiment: `rodbreak run` (a cascade, with its files) and `rodbreak shape`
(an equilibrium)."""

from __future__ import annotations

import errno
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Optional

import typer

from ..model.units import UserError
from .option_names import named_options
from .output import as_list, emit
from .progress import cascade_options, feedback_for, note_compiling
from .settings import (CONFIG_HELP, JSON_HELP, RUN_SETTINGS, SHAPE_SETTINGS, api_settings, help_text,
                       load_config, material_from, model_from, option, resolve, setting_options)
from .stopping import saved_on_interrupt

Opt = typer.Option


#: the options of `rodbreak run`, in --help's order (each a setting of RUN_SETTINGS: kind, default, help)
RUN_OPTIONS = ("twist", "end-distance", "critical-stress", "min-fragment-length", "elements", "fracture-model",
               "crack-speed", "incubation-time", "material", "length", "radius", "density", "youngs-modulus",
               "poisson-ratio", "twist-damping", "criterion", "seed", "strength-disorder", "weibull-modulus",
               "shape-disorder", "duration", "cascade-window", "dt", "sample-interval", "free-fragments", "rod-model")


@setting_options(RUN_SETTINGS, RUN_OPTIONS, flags={"free-fragments": ("--free-fragments/--frozen-fragments",)})
def run(
    ctx: typer.Context,
    config: Optional[Path] = Opt(None, metavar="FILE", help=help_text(CONFIG_HELP)),
    output: Optional[str] = Opt(None, "--output", metavar="DIR", help=help_text(
        "folder for summary.json, trajectory.h5 and a VTK time series (cascade.vtkhdf), written only when "
        "the run is complete: a new or empty folder, or one of an earlier run (its files are replaced); "
        "a folder holding other files is refused (see --force), and so is a file")),
    force: bool = Opt(False, "--force", metavar="", help=help_text(
        "let --output write into a folder that holds other files: they are kept as they are (rodbreak "
        "replaces only the files it wrote there before, and refuses rather than replace a file it did "
        "not write)")),
    movie: bool = Opt(False, metavar="", help=help_text("also write cascade.mp4 and cascade.gif into --output")),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "write the cascade's history (energies, peak stress, space-time stress map) to FILE, .png, .pdf "
        "or .svg by its suffix, and its snapshots beside it (FILE's name + _snapshots)")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
    **given: object,
) -> None:
    """One experiment: twist, bend until the first fracture (replay --end-distance or predict
    --critical-stress), then the cascade."""
    settings = resolve(RUN_SETTINGS, given, load_config(config))
    if settings["end-distance"] is not None and settings["critical-stress"] is not None:
        raise UserError("give --end-distance (replay a measured trial) or --critical-stress (predict), not both")
    if movie and output is None:
        raise UserError("--movie writes into the --output folder: give --output DIR as well")
    if force and output is None:
        raise UserError("--force is about the --output folder: give --output DIR as well")
    check_figure_path(figure)
    folder = check_run_output(output, movie, force, figure)
    from ..solvers import cascade  # noqa: F401  (its imports, numba's among them, before the clock starts)

    written = []  # the run's --output folder, once complete: what Ctrl-C then says is saved
    with saved_on_interrupt(lambda: f"the run's files are saved in {written[0]}" if written else None):
        with feedback_for(ctx, as_json, delayed=True) as feedback:
            note_compiling(feedback)
            reporting = cascade_options(feedback)
            feedback.stage("run: building the loading path" if reporting
                           else "run: building the loading path, then the cascade")
            started = time.monotonic()
            result = run_experiment(settings, **reporting)
            summary = result.summary()
            note_relaxed_shape(summary)
            if folder is not None:
                feedback.stage(f"run: writing {folder}")
                summary["files"] = write_run_outputs(result, settings, folder, movie, force=force, figure=figure)
                written.append(folder)
            if figure is not None and not figures_inside(figure, folder):
                feedback.stage(f"run: drawing {figure}")
                summary["files"] = summary.get("files", []) + write_run_figures(result, figure)
            feedback.finish(f"run done in {time.monotonic() - started:.1f} s")
        emit(summary, as_json, "rodbreak run")


def check_figure_path(figure: Path | None) -> None:
    """UserError, before any work, unless --figure names a .png, .pdf or .svg file."""
    if figure is None:  # (no figure: no matplotlib, 0.5 s)
        return
    from ..output.plots.drawing import FIGURE_SUFFIXES

    if Path(figure).suffix.lower() not in FIGURE_SUFFIXES:
        raise UserError(f"--figure must end in {', '.join(FIGURE_SUFFIXES[:-1])} or {FIGURE_SUFFIXES[-1]} "
                        f"(its format), got {str(figure)!r}")


def snapshots_path(figure: Path) -> Path:
    """Where the snapshots figure of --figure FILE goes: FILE's name + _snapshots, same suffix."""
    figure = Path(figure)
    return figure.with_name(f"{figure.stem}_snapshots{figure.suffix}")


def write_run_figures(result, figure: Path) -> list[str]:
    """The cascade's history figure at figure and its snapshots beside it (each written
    atomically); their paths."""
    from ..output.plots import plot_cascade_history, plot_cascade_snapshots, save_figure

    Path(figure).parent.mkdir(parents=True, exist_ok=True)
    paths = save_figure(plot_cascade_history(result), figure)
    paths += save_figure(plot_cascade_snapshots(result), snapshots_path(figure))
    return [str(p) for p in paths]


def note_relaxed_shape(summary: dict) -> None:
    """A note on stderr where the shape disorder relaxed back to the unperturbed equilibrium."""
    amplitude, moved = summary["shape_disorder_m"], summary["shape_relaxation_m"]
    if amplitude and moved < 1e-3 * amplitude:
        typer.echo(f"rodbreak: note: the shape disorder relaxed back to the same equilibrium (it "
                   f"stays {moved:.2g} m from it): a naturally straight rod keeps no memory of "
                   "its shape, so shape disorder only selects between equilibria where several "
                   "exist; --strength-disorder breaks the mirror symmetry", err=True)


def run_experiment(settings: dict, progress: Callable[[float, float], None] | None = None):
    """The cascade of the settings' experiment, the twist protocol's (experiments_registry: replay if
    end-distance is set, else predict); progress(time, duration) [s] is handed to the cascade loop
    (progress.cascade_options tells whether it takes one)."""
    from ..experiments.registry import protocol_class
    from ..experiments.protocols import PointSpec

    with named_options():  # the material's own checks (critical_stress, min_fragment_length) name the options
        mat = material_from(settings)
    options = {**api_settings(settings, RUN_CASCADE_OPTIONS), "freeze_fragments": not settings["free-fragments"]}
    if progress is not None:
        options["progress"] = progress
    with named_options():  # a setting's message names its option (--crack-speed, --duration, --cascade-window)
        spec = PointSpec("twist", mat, {**api_settings(settings, ("end_distance", "critical_stress", "twist",
                                                                  "min_fragment_length", "n_elements", "criterion")),
                                        "fracture_model": model_from(settings), "cascade": options})
        return protocol_class("twist").run(spec)


#: the settings of `rodbreak run` that go to the cascade (run_cascade's options) as they are
RUN_CASCADE_OPTIONS = ("duration", "cascade_window", "dt", "sample_interval", "seed", "strength_disorder",
                       "weibull_modulus", "shape_disorder", "rod_model")


#: the files of a run's --output folder, and those written with --movie
RUN_FILES, MOVIE_FILES = ("summary.json", "trajectory.h5", "cascade.vtkhdf"), ("cascade.mp4", "cascade.gif")


def run_output_names(movie: bool) -> tuple[str, ...]:
    """The files a run writes into its --output folder."""
    return RUN_FILES + (MOVIE_FILES if movie else ())


def figures_inside(figure: Path | None, folder: Path | None) -> tuple[str, ...]:
    """The names of --figure's files (the history, its snapshots) where they go into the --output
    folder itself: they are then written with the run's files (and are rodbreak's there); else ()."""
    if figure is None or folder is None or \
            Path(os.path.realpath(figure)).parent != Path(os.path.realpath(folder)):
        return ()
    return Path(figure).name, snapshots_path(figure).name


def check_run_output(output: str | None, movie: bool, force: bool, figure: Path | None = None) -> Path | None:
    """The --output folder, or None; UserError or OutputFolderError, before any work, where it may
    not be written (io.folders.check_output_folder: a file, or a folder holding files rodbreak did
    not write, without --force), the --figure files in it counted as the run's."""
    from ..output.io.folders import check_output_folder

    if output is None:
        return None
    if not output.strip():
        raise UserError("--output must name a folder, got ''")
    folder = Path(output)
    check_output_folder(folder, run_output_names(movie) + figures_inside(figure, folder), **_folder_rules(force))
    return folder


def _folder_rules(force: bool) -> dict:
    """The rules of a run's --output folder for io.folders (which files a run folder holds)."""
    return dict(force=force, option="--output", legacy_names=RUN_FILES + MOVIE_FILES, required=RUN_FILES)


def write_run_outputs(result, settings: dict, folder: Path, movie: bool, *, force: bool = False,
                      figure: Path | None = None) -> list[str]:
    """summary.json, trajectory.h5 and a VTK series (and movies, and the --figure files where they
    go into folder: figures_inside) of a cascade into folder; their paths.

    They are written into a partial folder and go into folder only when all are complete
    (io.folders.output_folder: an interrupted or failed run leaves folder as it was, and never
    deletes a file rodbreak did not write). A full disk is an OSError (ENOSPC) naming the file."""
    from ..output import io
    from ..output.io.folders import output_folder

    folder = Path(folder)
    drawn = figures_inside(figure, folder)
    names = run_output_names(movie) + drawn
    attrs = {f"cli_{key.replace('-', '_')}": value for key, value in settings.items()}
    writers = {"summary.json": lambda path: io.dump_json(result.summary(), path),
               "trajectory.h5": lambda path: io.save_trajectory(result, path, seed=settings.get("seed"),
                                                                attrs=attrs),
               "cascade.vtkhdf": lambda path: io.write_vtk_series(result, path)}
    if movie:
        from ..output.movie import write_movie

        writers.update({name: (lambda path: write_movie(result, path)) for name in MOVIE_FILES})
    if drawn:
        from ..output.plots import plot_cascade_history, plot_cascade_snapshots, save_figure

        writers[drawn[0]] = lambda path: save_figure(plot_cascade_history(result), path)
        writers[drawn[1]] = lambda path: save_figure(plot_cascade_snapshots(result), path)
    with output_folder(folder, names, **_folder_rules(force)) as work:
        for name in names:
            write_output_file(writers[name], work / name, folder / name)
    return [str(folder / name) for name in names]


def write_output_file(write: Callable[[Path], object], path: Path, shown: Path) -> None:
    """write(path), then for an .mp4 a check that ffmpeg finished it (io.files.mp4_complete); a full
    disk (in any library's words: io.files.no_space_left) is an OSError ENOSPC naming shown
    (where the file was to go), without the half-closed writers' own complaints."""
    from ..output.io.files import mp4_complete, no_space_left, release_quietly

    try:
        write(path)
    except Exception as exc:
        if not no_space_left(exc):
            raise
        release_quietly(exc)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(shown)) from exc
    if path.suffix == ".mp4" and not mp4_complete(path):
        if shutil.disk_usage(path.parent).free < 2 ** 20:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(shown))
        raise OSError(errno.EIO, "ffmpeg did not finish the movie", str(shown))


def shape(
    ctx: typer.Context,
    config: Optional[Path] = Opt(None, metavar="FILE", help=help_text(CONFIG_HELP)),
    end_distance: Optional[str] = option(SHAPE_SETTINGS, "end-distance"),
    twist: Optional[str] = option(SHAPE_SETTINGS, "twist"),
    elements: Optional[str] = option(SHAPE_SETTINGS, "elements"),
    material: Optional[str] = option(SHAPE_SETTINGS, "material"),
    length: Optional[str] = option(SHAPE_SETTINGS, "length"),
    radius: Optional[str] = option(SHAPE_SETTINGS, "radius"),
    density: Optional[str] = option(SHAPE_SETTINGS, "density"),
    youngs_modulus: Optional[str] = option(SHAPE_SETTINGS, "youngs-modulus"),
    poisson_ratio: Optional[str] = option(SHAPE_SETTINGS, "poisson-ratio"),
    twist_damping: Optional[str] = option(SHAPE_SETTINGS, "twist-damping"),
    critical_stress: Optional[str] = option(SHAPE_SETTINGS, "critical-stress"),
    criterion: Optional[str] = option(SHAPE_SETTINGS, "criterion"),
    ends: Optional[str] = option(SHAPE_SETTINGS, "ends"),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "write a figure of the shape to FILE: .png, .pdf or .svg by its suffix (no suffix: both .png and .pdf)")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """The equilibrium of a rod twisted by --twist with its ends --end-distance apart."""
    from ..solvers.statics import equilibrium

    settings = resolve(SHAPE_SETTINGS, dict(
        end_distance=end_distance, twist=twist, elements=elements, material=material, length=length,
        radius=radius, density=density, youngs_modulus=youngs_modulus, poisson_ratio=poisson_ratio,
        twist_damping=twist_damping, critical_stress=critical_stress, criterion=criterion, ends=ends),
        load_config(config))
    if settings["end-distance"] is None:
        raise UserError("--end-distance is required (e.g. '18cm')")
    ends = settings["ends"]
    boundary = shape_boundary(ends, settings["twist"])
    mat = material_from(settings)
    n = shape_elements(mat, settings["elements"])
    with feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback)
        eq = equilibrium(mat, settings["end-distance"], settings["twist"], n_elements=n,
                         criterion=settings["criterion"], boundary=boundary)
    payload = shape_summary(eq, n, mat.critical_stress, ends)
    if payload["above_critical_stress"]:
        typer.echo(f"rodbreak: note: the peak stress {eq.peak_stress:.4g} Pa is above sigma_c = "
                   f"{mat.critical_stress:.4g} Pa: a real rod would have broken before this shape",
                   err=True)
    if figure is not None:
        from ..output.plots import plot_equilibrium, save_figure

        payload["files"] = [str(p) for p in as_list(save_figure(plot_equilibrium(eq), figure))]
    emit(payload, as_json, "rodbreak shape")


#: the ends `rodbreak shape --ends` holds: None is the default hinged rotary stages
SHAPE_ENDS = ("hinged", "clamped", "pinned")


def shape_boundary(ends: str, twist: float) -> tuple | None:
    """The boundary conditions of `shape --ends` (the stage at the end is turned by --twist in statics);
    UserError naming --ends for an unknown kind, or --twist for pinned ends, which leave the twist free."""
    from ..model.boundary import Clamped, Pinned

    if ends not in SHAPE_ENDS:
        raise UserError(f"--ends must be one of {', '.join(SHAPE_ENDS)}, got {ends!r}")
    if ends == "clamped":
        return (Clamped("start"), Clamped("end"))
    if ends == "pinned":
        if twist != 0.0:
            raise UserError(f"--twist must be 0 with --ends pinned (ball joints leave the twist free), "
                            f"got {twist!r} rad")
        return (Pinned("start"), Pinned("end"))
    return None


def shape_elements(material, elements: int | str) -> int:
    """The element count of a shape: elements, or for 'auto' the cascade's converged mesh for the
    material's lambda (3 cm if it has none)."""
    if elements != "auto":
        return elements
    from ..rods.der.resolution import resolve as resolution

    lam = material.min_fragment_length if material.min_fragment_length is not None else 0.03
    return resolution(material, lam).n_elements


def shape_summary(eq, n_elements: int, critical_stress: float | None, ends: str = "hinged") -> dict:
    """What `rodbreak shape` reports of an equilibrium (SI, units in the keys)."""
    return {"ends": ends, "kappa_max_per_m": eq.kappa_max, "end_distance_m": eq.end_distance,
            "twist_rad": eq.twist, "energy_j": eq.energy, "end_force_n": eq.end_force,
            "end_torque_n_m": eq.end_torque, "peak_stress_pa": eq.peak_stress,
            "iterations": eq.iterations, "residual": eq.residual, "n_elements": n_elements,
            "critical_stress_pa": critical_stress,
            "above_critical_stress": (None if critical_stress is None
                                      else bool(eq.peak_stress >= critical_stress))}
