"""`rodbreak converge`: one experiment at a ladder of meshes, the change between successive
levels and a verdict."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..units import UserError
from .output import as_list, emit
from .settings import CONVERGE_SETTINGS, load_config, material_from, model_from, resolve

Opt = typer.Option


def converge(
    config: Optional[Path] = Opt(None, help="TOML file with any of the settings below"),
    twist: Optional[str] = Opt(None, help="total twist, e.g. '300deg'"),
    end_distance: Optional[str] = Opt(None, help="replay: end distance at fracture, e.g. '18cm'"),
    critical_stress: Optional[str] = Opt(None, help="predict: critical stress, e.g. '19MPa' (default: the material's)"),
    min_fragment_length: Optional[str] = Opt(None, help="minimum fragment length, e.g. '3cm'"),
    levels: Optional[str] = Opt(None, help="element counts, e.g. '100,200,400,800' (default: auto/4, auto/2, auto, 2 auto)"),
    fracture_model: Optional[str] = Opt(None, help="'dynamic' (default) or 'paper'"),
    crack_speed: Optional[str] = Opt(None, help="dynamic model: crack speed"),
    incubation_time: Optional[str] = Opt(None, help="dynamic model: incubation time"),
    criterion: Optional[str] = Opt(None, help="paper | von_mises | principal"),
    duration: Optional[str] = Opt(None, help="cascade time limit (2 ms)"),
    material: Optional[str] = Opt(None), length: Optional[str] = Opt(None),
    radius: Optional[str] = Opt(None), density: Optional[str] = Opt(None),
    youngs_modulus: Optional[str] = Opt(None), poisson_ratio: Optional[str] = Opt(None),
    twist_damping: Optional[str] = Opt(None),
    out: Optional[Path] = Opt(None, "--out", help="folder for convergence.csv, convergence.json and convergence.png"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable report"),
) -> None:
    """One experiment at a ladder of meshes: pieces, crack times and positions, kappa_c and C,
    the change between successive levels, and a verdict."""
    from ..convergence import converge_cascade

    settings = resolve(CONVERGE_SETTINGS, dict(
        twist=twist, end_distance=end_distance, critical_stress=critical_stress,
        min_fragment_length=min_fragment_length, levels=levels, fracture_model=fracture_model,
        crack_speed=crack_speed, incubation_time=incubation_time, criterion=criterion, duration=duration,
        material=material, length=length, radius=radius, density=density, youngs_modulus=youngs_modulus,
        poisson_ratio=poisson_ratio, twist_damping=twist_damping), load_config(config))
    ladder = parse_levels(settings["levels"])
    mat = material_from(settings)
    replay = settings["end-distance"] is not None
    report = converge_cascade(mat, settings["twist"], end_distance=settings["end-distance"],
                              critical_stress=None if replay else settings["critical-stress"],
                              min_fragment_length=settings["min-fragment-length"], levels=ladder,
                              fracture_model=model_from(settings), criterion=settings["criterion"],
                              duration=settings["duration"])
    payload = report.summary()
    if out is not None:
        payload["files"] = write_convergence(report, payload, out)
    if as_json:
        emit(payload, True, "")
        return
    print_convergence(report)
    for path in payload.get("files", []):
        typer.echo(path)


def parse_levels(levels: str | None) -> list[int] | None:
    """The element counts of a comma list ('100,200,400'), or None (the default ladder)."""
    if levels is None:
        return None
    try:
        return [int(x) for x in str(levels).split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--levels must be a comma list of integers, got {levels!r}") from None


def write_convergence(report, payload: dict, out: Path) -> list[str]:
    """convergence.csv, convergence.json (payload) and convergence.png into out; their paths."""
    from .. import io
    from ..convergence import plot_convergence
    from ..plots import save_figure

    out.mkdir(parents=True, exist_ok=True)
    table = out / "convergence.csv"
    with io.atomic_write(table, "w") as fh:
        report.table().to_csv(fh, index=False)
    report_path = io.dump_json(payload, out / "convergence.json")
    figure = as_list(save_figure(plot_convergence(report), out / "convergence.png"))
    return [str(table), str(report_path)] + [str(p) for p in figure]


def print_convergence(report) -> None:
    """The convergence table on the terminal."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"rodbreak converge ({report.settings.get('fracture_model')} model)")
    for name in ("N", "dt (ns)", "edges/lambda", "pieces", "crack times (us)", "kappa_c (1/m)", "C",
                 "max time change", "ok"):
        table.add_column(name)
    for row in report.rows:
        change = row.get("max_time_change")
        table.add_row(str(row["n_elements"]), f"{row['dt_s'] * 1e9:.0f}", f"{row['edges_per_lambda']:.1f}",
                      str(row["n_fragments"]), " ".join(f"{t * 1e6:.1f}" for t in row["crack_times_s"]),
                      f"{row['kappa_c_per_m']:.4g}", "-" if row["C"] is None else f"{row['C']:.3f}",
                      "-" if change is None else f"{100 * change:.1f} %", str(row.get("ok", "-")))
    console = Console()
    console.print(table)
    console.print(report.verdict)
