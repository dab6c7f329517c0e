"""`rodbreak converge`: one experiment at a ladder of meshes, the change between successive
levels and a verdict."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..model.units import UserError, parse_integer, shown
from .option_names import COMMON_OPTION_NAMES, named_options
from .output import as_list, emit
from .progress import Feedback, feedback_for, note_compiling
from .settings import (CONFIG_HELP, JSON_HELP, CONVERGE_SETTINGS, help_text, load_config, material_from,
                       model_from, option, resolve)

Opt = typer.Option
#: converge's settings by their Python names in the library's messages, and its options (the mesh is --levels)
CONVERGE_OPTION_NAMES = {**COMMON_OPTION_NAMES, "n_elements": "--levels", "levels": "--levels"}


def converge(
    ctx: typer.Context,
    config: Optional[Path] = Opt(None, metavar="FILE", help=help_text(CONFIG_HELP)),
    twist: Optional[str] = option(CONVERGE_SETTINGS, "twist"),
    end_distance: Optional[str] = option(CONVERGE_SETTINGS, "end-distance"),
    critical_stress: Optional[str] = option(CONVERGE_SETTINGS, "critical-stress"),
    min_fragment_length: Optional[str] = option(CONVERGE_SETTINGS, "min-fragment-length"),
    levels: Optional[str] = option(CONVERGE_SETTINGS, "levels"),
    fracture_model: Optional[str] = option(CONVERGE_SETTINGS, "fracture-model"),
    crack_speed: Optional[str] = option(CONVERGE_SETTINGS, "crack-speed"),
    incubation_time: Optional[str] = option(CONVERGE_SETTINGS, "incubation-time"),
    criterion: Optional[str] = option(CONVERGE_SETTINGS, "criterion"),
    rod_model: Optional[str] = option(CONVERGE_SETTINGS, "rod-model"),
    duration: Optional[str] = option(CONVERGE_SETTINGS, "duration"),
    material: Optional[str] = option(CONVERGE_SETTINGS, "material"),
    length: Optional[str] = option(CONVERGE_SETTINGS, "length"),
    radius: Optional[str] = option(CONVERGE_SETTINGS, "radius"),
    density: Optional[str] = option(CONVERGE_SETTINGS, "density"),
    youngs_modulus: Optional[str] = option(CONVERGE_SETTINGS, "youngs-modulus"),
    poisson_ratio: Optional[str] = option(CONVERGE_SETTINGS, "poisson-ratio"),
    twist_damping: Optional[str] = option(CONVERGE_SETTINGS, "twist-damping"),
    out: Optional[Path] = Opt(None, "--out", metavar="DIR", help=help_text(
        "folder for convergence.csv, convergence.json and convergence.png (beside any other files, which "
        "are kept; a file of those names that rodbreak did not write is refused)")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """One experiment at a ladder of meshes: pieces, crack times and positions, kappa_c and C,
    the change between successive levels, and a verdict."""
    from ..experiments.convergence import converge_cascade

    settings = resolve(CONVERGE_SETTINGS, dict(
        twist=twist, end_distance=end_distance, critical_stress=critical_stress,
        min_fragment_length=min_fragment_length, levels=levels, fracture_model=fracture_model,
        crack_speed=crack_speed, incubation_time=incubation_time, criterion=criterion, rod_model=rod_model,
        duration=duration,
        material=material, length=length, radius=radius, density=density, youngs_modulus=youngs_modulus,
        poisson_ratio=poisson_ratio, twist_damping=twist_damping), load_config(config))
    if settings["end-distance"] is not None and settings["critical-stress"] is not None:
        raise UserError("give --end-distance (replay a measured trial) or --critical-stress (predict), not both")
    given = [f"--{name}" for name in ("crack-speed", "incubation-time") if settings[name] is not None]
    if settings["fracture-model"] == "paper" and given:
        raise UserError(f"{' and '.join(given)} {'apply' if len(given) > 1 else 'applies'} to --fracture-model "
                        "dynamic only; the paper model breaks instantly")
    ladder = parse_levels(settings["levels"])
    if out is not None:
        check_convergence_folder(out)
    with named_options(CONVERGE_OPTION_NAMES):
        mat = material_from(settings)
    replay = settings["end-distance"] is not None
    from ..solvers import cascade  # noqa: F401  (its imports, numba's among them, before the clock starts)

    with feedback_for(ctx, as_json, delayed=True) as feedback:
        note_compiling(feedback)
        started = time.monotonic()
        feedback.stage("converge: choosing the meshes")
        with named_options(CONVERGE_OPTION_NAMES):
            report = converge_cascade(mat, settings["twist"], end_distance=settings["end-distance"],
                                      critical_stress=None if replay else settings["critical-stress"],
                                      min_fragment_length=settings["min-fragment-length"], levels=ladder,
                                      fracture_model=model_from(settings), criterion=settings["criterion"],
                                      duration=settings["duration"], rod_model=settings["rod-model"],
                                      progress=level_progress(feedback, ladder))
        feedback.finish(f"converge done in {time.monotonic() - started:.1f} s")
    payload = report.summary()
    if out is not None:
        payload["files"] = write_convergence(report, payload, out)
    if as_json:
        emit(payload, True, "")
        return
    print_convergence(report)
    for path in payload.get("files", []):
        typer.echo(path)


def level_progress(feedback: Feedback, levels: list[int] | None):
    """A progress(k, n_elements) for converge_cascade: 'converge: mesh 2/4, 400 elements'."""

    def report(k: int, n_elements: int) -> None:
        count = f"/{len(levels)}" if levels else ""
        feedback.stage(f"converge: mesh {k + 1}{count}, {n_elements} elements")

    return report


def parse_levels(levels: str | list | None) -> list[int] | None:
    """The element counts of a comma list ('100,200,400') or a list (a TOML array), or None (the
    default ladder): at least two increasing integers in [2, MAX_ELEMENTS]; UserError naming --levels."""
    from ..rods.der.resolution import MAX_ELEMENTS

    if levels is None:
        return None
    items = levels if isinstance(levels, list) else [x for x in str(levels).split(",") if x.strip()]
    try:
        ladder = [parse_integer(x, "--levels") for x in items]
    except ParameterError:
        raise UserError(f"--levels must be a comma list of integers, e.g. 100,200,400, got {shown(levels)}") from None
    increasing = all(a < b for a, b in zip(ladder, ladder[1:]))
    if len(ladder) < 2 or not increasing or not 2 <= ladder[0] <= ladder[-1] <= MAX_ELEMENTS:
        raise UserError(f"--levels must be at least two increasing element counts in [2, {MAX_ELEMENTS}], "
                        f"got {shown(ladder)}")
    return ladder


#: the files `converge --out` writes
CONVERGENCE_FILES = ("convergence.csv", "convergence.json", "convergence.png")
#: the keys of every convergence.json rodbreak wrote (how a folder of an earlier version, with no record, is known)
CONVERGENCE_KEYS = ("converged", "verdict", "levels")


def convergence_folder_rules(out: Path) -> dict:
    """How --out is checked (io.folders): beside other files, never over one rodbreak did not write;
    a folder without rodbreak's record is an earlier converge's only if its convergence.json is a report."""
    import json

    try:
        report = json.loads((Path(out) / "convergence.json").read_text(encoding="utf-8"))
        ours = isinstance(report, dict) and all(key in report for key in CONVERGENCE_KEYS)
    except (OSError, ValueError, UnicodeDecodeError):
        ours = False
    return dict(force=True, force_flag=None, option="--out", required=("convergence.json",),
                legacy_names=CONVERGENCE_FILES if ours else ())


def check_convergence_folder(out: Path) -> None:
    """UserError, before any mesh runs, where --out cannot take the convergence files (io.folders)."""
    from ..output.io.folders import check_output_folder

    check_output_folder(out, CONVERGENCE_FILES, **convergence_folder_rules(out))


def write_convergence(report, payload: dict, out: Path) -> list[str]:
    """convergence.csv, convergence.json (payload) and convergence.png into out, all or none
    (io.folders.output_folder); their paths."""
    from ..output import io
    from ..experiments.convergence import plot_convergence
    from ..output.io.folders import output_folder
    from ..output.plots import save_figure

    with output_folder(out, CONVERGENCE_FILES, **convergence_folder_rules(out)) as work:
        with io.atomic_write(work / "convergence.csv", "w") as fh:
            report.table().to_csv(fh, index=False)
        io.dump_json(payload, work / "convergence.json")
        figures = as_list(save_figure(plot_convergence(report), work / "convergence.png"))
    return [str(out / name) for name in CONVERGENCE_FILES[:2]] + [str(out / Path(p).name) for p in figures]


#: the columns of the printed convergence table (level_cells), also the README's
LEVEL_COLUMNS = ("N", "dt (ns)", "edges/lambda", "pieces", "crack times (us)", "kappa_c (1/m)", "C",
                 "max time change", "ok")


def level_cells(row: dict) -> list[str]:
    """The printed cells of one level of a convergence report (LEVEL_COLUMNS): dt in ns, crack
    times in us, the change as a percentage ('pieces differ' where the count changed, '-' at the first)."""
    change = row.get("max_time_change")
    if "same_count" not in row:
        change_text = "-"
    elif not row["same_count"]:
        change_text = "pieces differ"
    else:
        change_text = "-" if change is None else f"{100 * change:.1f} %"
    return [str(row["n_elements"]), f"{row['dt_s'] * 1e9:.0f}", f"{row['edges_per_lambda']:.1f}",
            str(row["n_fragments"]), " ".join(f"{t * 1e6:.1f}" for t in row["crack_times_s"]),
            f"{row['kappa_c_per_m']:.4g}", "-" if row["C"] is None else f"{row['C']:.3f}",
            change_text, str(row.get("ok", "-"))]


def print_convergence(report) -> None:
    """The convergence table on the terminal."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"rodbreak converge ({report.settings.get('fracture_model')} model)")
    for name in LEVEL_COLUMNS:
        table.add_column(name)
    for row in report.rows:
        table.add_row(*level_cells(row))
    console = Console()
    console.print(table)
    console.print(report.verdict)
