"""The commands of the two limits the paper's protocols lie between: `rodbreak release` (a bent
rod suddenly let go, Audoly and Neukirch 2005) and `rodbreak impact` (a straight rod struck
axially, Gladden et al. 2005)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..material import preset
from ..units import UserError, parse_quantity, parse_range
from .experiment import check_figure_path
from .output import emit
from .progress import SweepWatch, feedback_for, note_compiling
from .settings import CASCADE_SETTINGS, JSON_HELP, help_text
from .studies import MODEL_HELP, NO_SCHEDULER, OUT_HELP, SCHEDULER_HELP, WORKERS_HELP

Opt = typer.Option

#: --figure of both commands
FIGURE_HELP = "write the figure to FILE (.png, .pdf or .svg)"


def release(
    ctx: typer.Context,
    curvature: Optional[str] = Opt(None, metavar="CURVATURE", help=help_text(
        "release a circular arc of this uniform curvature kappa0, held by clamps, e.g. '10 1/m'",
        "none: the elastica of --end-distance")),
    end_distance: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "release the elastica bent (and twisted by --twist) to this end-to-end distance D, e.g. 18cm")),
    twist: str = Opt("0deg", metavar="ANGLE", help=help_text("total twist Tw of the elastica, e.g. 300deg")),
    mode: str = Opt("cut", metavar="MODE", help=help_text(
        "cut: a crack at --position; end: the far end let go (the joint next to its holder cut)")),
    position: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "arc length of the cut, e.g. 12cm", "L / 2")),
    min_fragment_length: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "minimum fragment length lambda of a second fracture, e.g. 3cm", "the material's, else 3 cm")),
    critical_stress: Optional[str] = Opt(None, metavar="STRESS", help=help_text(
        "critical stress of a second fracture, e.g. 19MPa", "the peak stress before the release")),
    elements: str = Opt("auto", metavar="N", help=help_text(CASCADE_SETTINGS["elements"].help)),
    fracture_model: str = Opt("dynamic", metavar="MODEL", help=help_text(
        "dynamic: the cut opens over the crack's opening time (the similarity solution holds after "
        "it); paper: at once")),
    duration: Optional[str] = Opt(None, metavar="TIME", help=help_text(
        "time simulated after the release, e.g. 1ms", "the similarity window and a quarter more, at least 1 ms")),
    material: str = Opt("spaghetti", metavar="NAME", help=help_text("material preset")),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(FIGURE_HELP)),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """A bent rod suddenly let go: its curvature overshoot and a second fracture.

    The overshoot is compared with the similarity solution kappa/kappa0 = f(s / sqrt(c_b t)), largest 1.428 at s^2 = 4 pi c_b t.
    JSON keys (README): overshoot (the largest kappa/kappa0 in the similarity window), second_fracture, window_s, ..."""
    from ..release import Release
    from ..resolution import parse_elements

    check_figure_path(figure)
    mat = preset(material)
    settings = dict(
        curvature=None if curvature is None else parse_quantity(curvature, "curvature", "--curvature"),
        end_distance=None if end_distance is None else parse_quantity(end_distance, "length", "--end-distance"),
        twist=parse_quantity(twist, "angle", "--twist"), mode=mode,
        position=None if position is None else parse_quantity(position, "length", "--position"),
        min_fragment_length=None if min_fragment_length is None else parse_quantity(
            min_fragment_length, "length", "--min-fragment-length"),
        sigma_c=None if critical_stress is None else parse_quantity(critical_stress, "stress", "--critical-stress"),
        n_elements=parse_elements(elements), fracture_model=fracture_model,
        duration=None if duration is None else parse_quantity(duration, "time", "--duration"))
    with feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, None)
        result = Release(mat, **settings).run()
    summary = result.summary()
    if figure is not None:
        from ..plots import save_figure
        from ..plots.release import plot_release

        summary["figure"] = str(save_figure(plot_release(result), figure)[0])
    emit(summary, as_json, "rodbreak release")


def impact(
    ctx: typer.Context,
    speed: str = Opt("30m/s", metavar="SPEEDS", help=help_text(
        "impact speed V, or several (a comma list or 'start:stop:count') for the fragment-length "
        "exponent, e.g. 10m/s,20m/s,40m/s")),
    out: Optional[Path] = Opt(None, "--out", metavar="DIR", help=help_text(
        "output folder of a sweep over several speeds (" + OUT_HELP + ")", "none: one speed, nothing written")),
    samples: int = Opt(1, metavar="N", help=help_text("runs (seeds of the straightness error) per speed")),
    drive: str = Opt("struck", metavar="DRIVE", help=help_text(
        "struck: the rod moves at V onto a held end (dropped onto a plate); both: both ends driven "
        "towards each other at V/2")),
    min_fragment_length: str = Opt("2mm", metavar="LENGTH", help=help_text(
        "minimum fragment length lambda; the fragments follow it (README), e.g. 2mm")),
    imperfection: str = Opt("1um", metavar="LENGTH", help=help_text(
        "RMS of the initial straightness error the buckling grows from, e.g. 1um")),
    seed: int = Opt(1, metavar="SEED", help=help_text("random seed of the straightness error")),
    elements: str = Opt("auto", metavar="N", help=help_text(
        "number of rod elements N, or auto: the cascade's converged mesh, and at least 10 edges per "
        "buckling wavelength")),
    fracture_model: str = Opt("dynamic", metavar="MODEL", help=help_text(MODEL_HELP)),
    duration: Optional[str] = Opt(None, metavar="TIME", help=help_text(
        "time simulated, e.g. 1ms", "2 L / c plus 12 e-foldings of the fastest buckling mode")),
    material: str = Opt("spaghetti", metavar="NAME", help=help_text("material preset")),
    workers: Optional[int] = Opt(None, metavar="N", help=help_text(WORKERS_HELP, "all cores")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        FIGURE_HELP + "; several speeds: fragment length and the measured buckling wavelength against V")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """A straight rod struck axially at speed V: dynamic buckling, fracture and fragment lengths.

    Over several speeds (--out) the fragment length and the measured buckling wavelength are fitted as power laws of V, to compare with Gladden et al.'s -1/2.
    JSON keys (README): one speed: n_fragments, measured_buckling_wavelength_m, impact_stress_pa, ...; several: exponent, wavelength_exponent, ..."""
    from ..resolution import parse_elements
    from .studies import at_least_one

    check_figure_path(figure)
    speeds = parse_range(speed, "speed", "--speed")
    settings = {"drive": drive,
                "min_fragment_length": parse_quantity(min_fragment_length, "length", "--min-fragment-length"),
                "imperfection": parse_quantity(imperfection, "length", "--imperfection"),
                "fracture_model": fracture_model, "n_elements": parse_elements(elements), "material": material}
    if duration is not None:
        settings["duration"] = parse_quantity(duration, "time", "--duration")
    if at_least_one("--samples", samples) == 1 and len(speeds) == 1:
        summary = _one_impact(ctx, float(speeds[0]), seed, settings, figure, as_json)
    else:
        if out is None:
            raise UserError("--out must be given for several speeds or samples (the sweep's folder, resumable)")
        summary = _impact_sweep(ctx, speeds, samples, seed, settings, out, workers, scheduler, figure, as_json)
    emit(summary, as_json, "rodbreak impact")


def _one_impact(ctx, speed: float, seed: int, settings: dict, figure, as_json: bool) -> dict:
    """One impact run's summary (impact.impact_summary), its cascade figure if asked for."""
    from ..impact import Impact, impact_summary

    options = dict(settings)
    mat = preset(options.pop("material"))
    with feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, None)
        result = Impact(mat, speed, seed=seed, **options).run()
    summary = impact_summary(result)
    if figure is not None:
        from ..plots import plot_cascade_history, save_figure

        summary["figure"] = str(save_figure(plot_cascade_history(result), figure)[0])
    return summary


def _impact_sweep(ctx, speeds, samples: int, seed: int, settings: dict, out: Path, workers,
                  scheduler, figure, as_json: bool) -> dict:
    """Impact runs over speeds x samples as a resumable sweep in out, the exponent fit and its figure."""
    from ..impact import impact_exponent
    from ..io import write_table
    from ..sweep import ensemble_points, run_sweep

    base = [{"protocol": "impact", "speed": float(v), **settings} for v in speeds]
    points = ensemble_points(base, samples, seed)
    with feedback_for(ctx, as_json) as feedback:
        note_compiling(feedback, scheduler)
        feedback.watch(SweepWatch(feedback, out, "impact"))
        table = run_sweep("rodbreak.protocols:run_point", points, out, workers=workers,
                          scheduler=scheduler, progress=False)
    ok = table[table["status"] == "ok"]
    fit = impact_exponent(ok)
    wavelength_fit = _wavelength_fit(ok)
    summary = {"speeds_m_s": [float(v) for v in speeds], "runs": int(len(ok)),
               "exponent": fit.exponent, "exponent_stderr": fit.exponent_stderr,
               "wavelength_exponent": None if wavelength_fit is None else wavelength_fit.exponent,
               "wavelength_exponent_stderr": None if wavelength_fit is None else wavelength_fit.exponent_stderr,
               "gladden_exponent": -0.5, "table": str(out / "results.csv")}
    by_speed = ok.groupby("speed_m_s")[["n_fragments", "mean_fragment_length_m",
                                        "measured_buckling_wavelength_m"]].mean().reset_index()
    summary["by_speed"] = str(write_table(by_speed, out / "impact_by_speed.csv"))
    if figure is not None:
        from ..plots import save_figure
        from ..plots.impact import plot_impact_scaling

        summary["figure"] = str(save_figure(plot_impact_scaling(ok, fit, wavelength_fit), figure)[0])
    return summary


def _wavelength_fit(table):
    """The measured buckling wavelength's power law in V, None where fewer than 3 speeds have one."""
    from ..impact import impact_exponent
    from ..material import ParameterError

    try:
        return impact_exponent(table, "measured_buckling_wavelength_m")
    except ParameterError:
        return None
