"""The commands of the two limits the paper's protocols lie between: `rodbreak release` (a bent
rod suddenly let go, Audoly and Neukirch 2005) and `rodbreak impact` (a straight rod struck
axially, Gladden et al. 2005)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..model.material import preset
from ..model.units import UserError, parse_quantity, parse_range
from .experiment import check_figure_path
from .option_names import COMMON_OPTION_NAMES
from .option_names import named_options as named_settings
from .output import emit
from .progress import SweepWatch, feedback_for, note_compiling
from .settings import CASCADE_SETTINGS, JSON_HELP, help_text, integer_parser, typed_default
from .studies import MODEL_HELP, NO_SCHEDULER, SCHEDULER_HELP, WORKERS_HELP

Opt = typer.Option
#: --cascade-window of both commands (the settings registry's)
WINDOW = CASCADE_SETTINGS["cascade-window"]

#: --figure of both commands
FIGURE_HELP = "write the figure to FILE (.png, .pdf or .svg)"
#: the names rodbreak.experiments.release and rodbreak.experiments.impact give their settings in messages, and the options that set them
OPTION_NAMES = {**COMMON_OPTION_NAMES, "curvature": "--curvature", "position": "--position", "mode": "--mode",
                "drive": "--drive", "speed": "--speed", "imperfection": "--imperfection", "seed": "--seed"}


def named_options():
    """The release's and impact's ParameterErrors naming a setting as UserErrors naming its option."""
    return named_settings(OPTION_NAMES)


def positive_quantity(text: str, kind: str, option: str) -> float:
    """An option's quantity in SI, UserError naming the option unless > 0."""
    value = parse_quantity(text, kind, option)
    if not value > 0.0:
        raise UserError(f"{option} must be > 0, got {text!r}")
    return value


def release(
    ctx: typer.Context,
    curvature: Optional[str] = Opt(None, metavar="CURVATURE", help=help_text(
        "release a circular arc of this uniform curvature kappa0, held by clamps, e.g. '10 1/m'",
        "none: the elastica of --end-distance")),
    end_distance: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "release the elastica bent (and twisted by --twist) to this end-to-end distance D, e.g. 18cm")),
    twist: Optional[str] = Opt(None, metavar="ANGLE", help=help_text(
        "total twist Tw of the elastica (with --end-distance), e.g. 300deg", "0 deg")),
    mode: str = Opt("cut", metavar="MODE", help=help_text(
        "cut: a crack at --position; end: the far end let go (the joint next to its holder cut)")),
    position: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "arc length of the cut (--mode cut), e.g. 12cm", "L / 2")),
    min_fragment_length: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "minimum fragment length lambda of a second fracture, e.g. 3cm", "the material's, else 3 cm")),
    critical_stress: Optional[str] = Opt(None, metavar="STRESS", help=help_text(
        "critical stress of a second fracture, e.g. 19MPa", "the peak stress before the release")),
    elements: str = Opt(typed_default("elements"), metavar="N", help=help_text(CASCADE_SETTINGS["elements"].help)),
    fracture_model: str = Opt(typed_default("fracture-model"), metavar="MODEL", help=help_text(
        "dynamic: the cut opens over the crack's opening time (the similarity solution holds after "
        "it); paper: at once")),
    rod_model: str = Opt(typed_default("rod-model"), metavar="MODEL", help=help_text(
        CASCADE_SETTINGS["rod-model"].help)),
    duration: Optional[str] = Opt(None, metavar="TIME", help=help_text(
        "time simulated after the release, e.g. 1ms", "the similarity window and a quarter more, at least 1 ms")),
    cascade_window: Optional[str] = Opt(None, metavar="TIME", help=help_text(WINDOW.help, WINDOW.shown)),
    material: str = Opt(typed_default("material"), metavar="NAME", help=help_text("material preset")),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(FIGURE_HELP)),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """A bent rod suddenly let go: its curvature overshoot and a second fracture.

    The overshoot is compared with the similarity solution kappa/kappa0 = f(s / sqrt(c_b t)), largest 1.428 at s^2 = 4 pi c_b t.
    JSON keys (README): overshoot (the largest kappa/kappa0 in the similarity window), second_fracture, window_s, ..."""
    from ..experiments.release import Release
    from ..model.fracture import fracture_model as fracture_model_of
    from ..rods.base import check_rod_model

    check_figure_path(figure)
    with named_options():
        mat = preset(material)
        fracture_model_of(fracture_model)
        check_rod_model(rod_model)
    check_release_options(curvature, end_distance, twist, mode, position)
    settings = dict(
        curvature=None if curvature is None else positive_quantity(curvature, "curvature", "--curvature"),
        end_distance=None if end_distance is None else release_end_distance(mat, end_distance),
        twist=0.0 if twist is None else parse_quantity(twist, "angle", "--twist"), mode=mode,
        position=None if position is None else release_position(mat, position),
        min_fragment_length=None if min_fragment_length is None else positive_quantity(
            min_fragment_length, "length", "--min-fragment-length"),
        sigma_c=None if critical_stress is None else positive_quantity(critical_stress, "stress", "--critical-stress"),
        n_elements=release_elements(elements), fracture_model=fracture_model, rod_model=rod_model,
        duration=None if duration is None else positive_quantity(duration, "time", "--duration"),
        **window_option(cascade_window))
    with feedback_for(ctx, as_json) as feedback, named_options():
        note_compiling(feedback, None)
        result = Release(mat, **settings).run()
    summary = result.summary()
    if figure is not None:
        from ..experiments.registry import protocol_class
        from ..output.plots import save_figure

        drawn = protocol_class("release", sweepable=False).figure(result)  # the protocol's own figure
        summary["figure"] = str(save_figure(drawn, figure)[0])
    emit(summary, as_json, "rodbreak release")


def check_release_options(curvature, end_distance, twist, mode: str, position) -> None:
    """UserError where the release's options contradict or would be ignored (the texts as typed)."""
    from ..experiments.release import RELEASE_MODES

    if (curvature is None) == (end_distance is None):
        raise UserError("give exactly one of --end-distance (release the elastica) or --curvature (release a "
                        "clamped arc)")
    if mode not in RELEASE_MODES:
        raise UserError(f"--mode must be one of {', '.join(RELEASE_MODES)}, got {mode!r}")
    if mode == "end" and position is not None:
        raise UserError("--position is where --mode cut cuts; --mode end frees the far end: drop --position")
    if curvature is not None and twist is not None:
        raise UserError("--twist is the twist of the elastica (--end-distance); a clamped arc (--curvature) is "
                        "not twisted: drop --twist")


def release_end_distance(material, text: str) -> float:
    """--end-distance [m] of the held elastica, in (0, L)."""
    distance = parse_quantity(text, "length", "--end-distance")
    if not 0.0 < distance < material.length:
        raise UserError(f"--end-distance must be in (0, {material.length * 100:g} cm) (the rod length), got {text!r}")
    return distance


def release_position(material, text: str) -> float:
    """--position [m], in (0, L]."""
    position = parse_quantity(text, "length", "--position")
    if not 0.0 < position <= material.length:
        raise UserError(f"--position must be in (0, {material.length * 100:g} cm] (along the rod, L = "
                        f"{material.length * 100:g} cm), got {text!r}")
    return position


def release_elements(text: str) -> int | str:
    """--elements of a release: 'auto' or an integer in [MIN_RELEASE_ELEMENTS, MAX_ELEMENTS]."""
    from ..experiments.release import MIN_RELEASE_ELEMENTS
    from ..rods.der.resolution import MAX_ELEMENTS, parse_elements

    try:
        n_elements = parse_elements(text)
    except ParameterError:
        n_elements = None
    if n_elements is None or (n_elements != "auto" and n_elements < MIN_RELEASE_ELEMENTS):
        raise UserError(f"--elements must be 'auto' or an integer in [{MIN_RELEASE_ELEMENTS}, {MAX_ELEMENTS}] "
                        f"(a cut needs two edges on each side), got {text!r}")
    return n_elements


def impact(
    ctx: typer.Context,
    speed: str = Opt("30m/s", metavar="SPEEDS", help=help_text(
        "impact speed V, or several, at least 3 different (a comma list or 'start:stop:count'), for the "
        "fragment-length exponent, e.g. 10m/s,20m/s,40m/s")),
    out: Optional[str] = Opt(None, "--out", metavar="DIR", help=help_text(
        "output folder of a sweep over several speeds; rerun the same command to resume an interrupted "
        "sweep (finished points are kept)", "none: one speed, nothing written")),
    samples: int = Opt(1, parser=integer_parser("--samples"), metavar="N",
                       help=help_text("runs (seeds of the straightness error) per speed")),
    drive: str = Opt("struck", metavar="DRIVE", help=help_text(
        "struck: the rod moves at V onto a held end (dropped onto a plate); both: both ends driven "
        "towards each other at V/2")),
    min_fragment_length: str = Opt("2mm", metavar="LENGTH", help=help_text(
        "minimum fragment length lambda; the fragments follow it (README), e.g. 2mm")),
    imperfection: str = Opt("1um", metavar="LENGTH", help=help_text(
        "RMS of the initial straightness error the buckling grows from, e.g. 1um")),
    seed: int = Opt(1, parser=integer_parser("--seed"), metavar="SEED",
                    help=help_text("random seed of the straightness error")),
    elements: str = Opt(typed_default("elements"), metavar="N", help=help_text(
        "number of rod elements N, or auto: the cascade's converged mesh, and at least 10 edges per "
        "buckling wavelength")),
    fracture_model: str = Opt(typed_default("fracture-model"), metavar="MODEL", help=help_text(MODEL_HELP)),
    rod_model: str = Opt(typed_default("rod-model"), metavar="MODEL", help=help_text(
        CASCADE_SETTINGS["rod-model"].help)),
    duration: Optional[str] = Opt(None, metavar="TIME", help=help_text(
        "time simulated, e.g. 1ms", "2 L / c plus 12 e-foldings of the fastest buckling mode")),
    cascade_window: Optional[str] = Opt(None, metavar="TIME", help=help_text(WINDOW.help, WINDOW.shown)),
    material: str = Opt(typed_default("material"), metavar="NAME", help=help_text("material preset")),
    workers: Optional[int] = Opt(None, parser=integer_parser("--workers"), metavar="N",
                                 help=help_text(WORKERS_HELP, "all cores, as many as fit in memory")),
    scheduler: Optional[str] = Opt(None, metavar="ADDRESS", help=help_text(SCHEDULER_HELP, NO_SCHEDULER)),
    figure: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        FIGURE_HELP + "; several speeds: fragment length and the measured buckling wavelength against V")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """A straight rod struck axially at speed V: dynamic buckling, fracture and fragment lengths.

    Over several speeds (--out) the fragment length and the measured buckling wavelength are fitted as power laws of V, to compare with Gladden et al.'s -1/2.
    JSON keys (README): one speed: n_fragments, measured_buckling_wavelength_m, impact_stress_pa, ...; several: exponent, wavelength_exponent, ..."""
    from .studies import at_least_one

    check_figure_path(figure)
    speeds = parse_range(speed, "speed", "--speed")
    settings = {"drive": drive, "min_fragment_length": impact_min_fragment_length(material, min_fragment_length),
                "imperfection": parse_quantity(imperfection, "length", "--imperfection"),
                "fracture_model": fracture_model, "n_elements": impact_elements(elements), "material": material,
                "rod_model": rod_model}
    check_impact_options(settings)
    if duration is not None:
        settings["duration"] = positive_quantity(duration, "time", "--duration")
    settings.update(window_option(cascade_window))
    if at_least_one("--samples", samples) == 1 and len(speeds) == 1:
        refuse_sweep_options(out=out, workers=workers, scheduler=scheduler)
        summary = _one_impact(ctx, float(speeds[0]), seed, settings, figure, as_json)
    else:
        folder = check_impact_sweep(preset(material), speeds, out, workers)
        summary = _impact_sweep(ctx, speeds, samples, seed, settings, folder, workers, scheduler, figure, as_json)
    emit(summary, as_json, "rodbreak impact")


def window_option(text: str | None) -> dict:
    """{'cascade_window': [s]} of a --cascade-window given, {} without one."""
    return {} if text is None else {"cascade_window": positive_quantity(text, "time", "--cascade-window")}


def impact_elements(text: str) -> int | str:
    """--elements of an impact: 'auto' or an integer in [2, MAX_ELEMENTS]; UserError naming it."""
    from ..rods.der.resolution import parse_elements

    with named_options():
        return parse_elements(text)


def impact_min_fragment_length(material: str, text: str) -> float:
    """--min-fragment-length [m] of an impact, in (0, L)."""
    with named_options():
        length = preset(material).length
    value = positive_quantity(text, "length", "--min-fragment-length")
    if value >= length:
        raise UserError(f"--min-fragment-length must be in (0, {length * 100:g} cm) (the rod length), got {text!r}")
    return value


def check_impact_options(settings: dict) -> None:
    """UserError naming the option where --drive, --fracture-model, --rod-model, --material or --imperfection is
    wrong, before any run (a sweep's points would fail one by one)."""
    from ..experiments.impact import IMPACT_DRIVES
    from ..model.fracture import fracture_model
    from ..rods.base import check_rod_model

    if settings["drive"] not in IMPACT_DRIVES:
        raise UserError(f"--drive must be one of {', '.join(IMPACT_DRIVES)}, got {settings['drive']!r}")
    with named_options():
        fracture_model(settings["fracture_model"])
        check_rod_model(settings["rod_model"])
        preset(settings["material"])
    if not settings["imperfection"] >= 0.0:
        raise UserError(f"--imperfection must be >= 0 m, got {settings['imperfection']:g} m")


#: the fewest different speeds the sweep's power-law fits take
MIN_FIT_SPEEDS = 3


def refuse_sweep_options(**given) -> None:
    """UserError naming the first sweep option (--out, --workers, --scheduler) given to a single impact run."""
    for name, value in given.items():
        if value is not None:
            raise UserError(f"--{name} is for a sweep over several speeds or --samples; one speed and one "
                            f"sample run here and write nothing: drop --{name}, or give several speeds")


def check_impact_sweep(material, speeds, out: str | None, workers: int | None) -> Path:
    """The sweep's folder; UserError, before any run, where a sweep of speeds [m/s] cannot give its
    exponent fit, has a speed out of range or no (or an empty) --out."""
    from ..experiments.impact import impact_speed
    from .studies import at_least_one, output_folder

    for value in speeds:
        try:
            impact_speed(material, float(value))
        except ParameterError as err:
            raise UserError(f"--{err}") from None
    distinct = sorted({float(v) for v in speeds})
    if len(distinct) < MIN_FIT_SPEEDS:
        raise UserError(f"--speed must give at least {MIN_FIT_SPEEDS} different speeds for the sweep's "
                        f"power-law fit of the fragment length, got {len(distinct)} "
                        f"({', '.join(f'{v:g} m/s' for v in distinct)}); for one run give one speed and leave --samples at 1")
    if out is None:
        raise UserError("--out must be given for several speeds or samples (the sweep's folder, resumable)")
    if workers is not None:
        at_least_one("--workers", workers)
    return output_folder(out)


def _one_impact(ctx, speed: float, seed: int, settings: dict, figure, as_json: bool) -> dict:
    """One impact run's summary (impact.impact_summary), its cascade figure if asked for."""
    from ..experiments.impact import Impact, impact_summary

    options = dict(settings)
    with named_options():
        mat = preset(options.pop("material"))
    with feedback_for(ctx, as_json) as feedback, named_options():
        note_compiling(feedback, None)
        result = Impact(mat, speed, seed=seed, **options).run()
    summary = impact_summary(result)
    if figure is not None:
        from ..experiments.registry import protocol_class
        from ..output.plots import save_figure

        summary["figure"] = str(save_figure(protocol_class("impact").figure(result), figure)[0])
    return summary


def _impact_sweep(ctx, speeds, samples: int, seed: int, settings: dict, out: Path, workers,
                  scheduler, figure, as_json: bool) -> dict:
    """Impact runs over speeds x samples as a resumable sweep in out, the exponent fit and its figure."""
    from ..output.io import write_table
    from ..studies.reproduce import point_bytes
    from ..studies.sweep import ensemble_points, run_sweep
    from .studies import check_where_options, saved_on_stop

    base = [{"protocol": "impact", "speed": float(v), **settings} for v in speeds]
    points = ensemble_points(base, samples, seed)
    # every point checked and planned before any runs; the workers that fit with the largest
    workers = check_where_options(workers, scheduler, point_bytes(points, "--speed"))
    with saved_on_stop(out), feedback_for(ctx, as_json) as feedback:  # finished points kept
        note_compiling(feedback, scheduler)
        feedback.watch(SweepWatch(feedback, out, "impact"))
        table = run_sweep("rodbreak.experiments.protocols:run_point", points, out, workers=workers,
                          scheduler=scheduler, progress=False)
    ok = table[table["status"] == "ok"]
    fit = _fragment_length_fit(ok, speeds, out)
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
        from ..output.plots import save_figure
        from ..output.plots.impact import plot_impact_scaling

        summary["figure"] = str(save_figure(plot_impact_scaling(ok, fit, wavelength_fit), figure)[0])
    return summary


def _fragment_length_fit(table, speeds, out: Path):
    """The fragment length's power law in V; UserError naming the speeds that did not break the
    rod where fewer than MIN_FIT_SPEEDS did (the runs stay in out)."""
    from ..experiments.impact import impact_exponent

    broken = {float(v) for v in table.loc[table["n_fragments"] >= 2, "speed_m_s"]}
    if len(broken) < MIN_FIT_SPEEDS:
        unbroken = sorted({float(v) for v in speeds} - broken)
        raise UserError(f"--speed: the rod broke at {len(broken)} of the {len({float(v) for v in speeds})} "
                        f"speeds, the fit needs {MIN_FIT_SPEEDS} (no fracture or no finished run at "
                        f"{', '.join(f'{v:g} m/s' for v in unbroken)}): add faster speeds or a longer "
                        f"--duration; the runs are kept in {out / 'results.csv'}")
    return impact_exponent(table)


def _wavelength_fit(table):
    """The measured buckling wavelength's power law in V, None where fewer than 3 speeds have one."""
    from ..experiments.impact import impact_exponent
    from ..errors import ParameterError

    try:
        return impact_exponent(table, "measured_buckling_wavelength_m")
    except ParameterError:
        return None
