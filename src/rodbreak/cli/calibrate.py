"""`rodbreak calibrate`: material constants from bench data (CSV files with units in their
headers), with propagated uncertainties, and measured fracture trials mapped to kappa_c."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..model.material import preset
from ..model.units import UserError, parse_quantity
from .option_names import named_options
from .output import emit
from .progress import feedback_for, note_compiling
from .settings import JSON_HELP, MATERIAL_SETTINGS, help_text

Opt = typer.Option


def calibrate(
    ctx: typer.Context,
    calipers: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of caliper diameters, column 'diameter [mm]' (any length unit in the brackets): the radius")),
    weighing: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of weighed samples, columns 'length [cm]' and 'mass [g]': the density")),
    buckling: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of Euler buckling on a scale, columns 'length [cm]' and 'mass [g]' (the reading at "
        "buckling): Young's modulus")),
    end_conditions: Optional[str] = Opt(None, metavar="ENDS", help=help_text(
        "ends of the buckling samples (with --buckling): pinned-pinned, fixed-free, fixed-fixed or fixed-pinned",
        "pinned-pinned")),
    pendulum: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of a torsion pendulum, columns 'length [cm]' and one of 'period [s]', 'frequency [Hz]', "
        "'angular_frequency [rad/s]': the shear modulus (needs --inertia)")),
    decay: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of a free pendulum decay, columns 'time [s]' and 'angle [deg]': the twist damping "
        "(needs --inertia and --decay-length)")),
    inertia: Optional[str] = Opt(None, metavar="INERTIA", help=help_text(
        "moment of inertia I_0 of the pendulum's bar, e.g. '2e-6 kg*m^2'", "none")),
    inertia_error: Optional[str] = Opt(None, metavar="INERTIA", help=help_text(
        "standard error of --inertia, e.g. '5e-8 kg*m^2'", "0")),
    decay_length: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "rod length of the decay run, e.g. 20cm", "none")),
    trials: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of fracture trials, columns 'twist [deg]', 'end_distance [cm]', 'fragments' and optionally "
        "'speed [mm/s]': each mapped to its critical curvature kappa_c")),
    strengths: Optional[Path] = Opt(None, metavar="FILE", help=help_text(
        "CSV of measured strengths, column 'strength [MPa]' and optionally 'length [cm]' (specimen "
        "lengths: the size effect): the Weibull modulus m and scale, by maximum likelihood")),
    strength_length: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "length whose Weibull scale is reported (with --strengths that have a 'length' column), e.g. 24cm",
        "the rod length L; without specimen lengths the specimens' own")),
    material: str = Opt("spaghetti", metavar="NAME", help=help_text("preset for the constants not measured")),
    length: Optional[str] = Opt(None, metavar="LENGTH", help=help_text(
        "rod length L of the experiments, e.g. 24cm", MATERIAL_SETTINGS["length"].shown)),
    output: Optional[Path] = Opt(None, metavar="DIR", help=help_text(
        "folder for constants.csv (and trials_kappa.csv with --trials), beside any other files, which are "
        "kept; a file of those names that rodbreak did not write is refused")),
    as_json: bool = Opt(False, "--json", metavar="", help=help_text(JSON_HELP)),
) -> None:
    """Material constants from bench data, with propagated uncertainties; trials mapped to kappa_c; Weibull strength statistics."""
    from ..studies import calibrate as cal

    refuse_unused(("--strength-length", strength_length, "--strengths", strengths),
                  ("--end-conditions", end_conditions, "--buckling", buckling),
                  ("--inertia", inertia, "--pendulum or --decay", pendulum or decay),
                  ("--inertia-error", inertia_error, "--inertia", inertia),
                  ("--decay-length", decay_length, "--decay", decay))
    if output is not None:
        check_calibration_folder(output, trials is not None)
    base = preset(material)
    rod_length = base.length if length is None else parse_quantity(length, "length", "--length")
    with file_option("--calipers", calipers):
        radius = cal.radius_from_csv(calipers) if calipers else base.radius
    r_value = float(radius)
    r_error = radius.stderr if isinstance(radius, cal.Estimate) else 0.0
    with file_option("--weighing", weighing):
        density = cal.density_from_csv(weighing, r_value, r_error) if weighing else base.density
    with file_option("--buckling", buckling):
        youngs = (cal.buckling_from_csv(buckling, r_value, r_error, end_conditions or "pinned-pinned") if buckling
                  else base.youngs_modulus)
    if (pendulum is not None or decay is not None) and inertia is None:
        raise UserError("--inertia is required with --pendulum or --decay (e.g. '2e-6 kg*m^2')")
    i0 = parse_quantity(inertia, "moment_of_inertia", "--inertia") if inertia else None
    i0_err = parse_quantity(inertia_error, "moment_of_inertia", "--inertia-error") if inertia_error else 0.0
    with file_option("--pendulum", pendulum):
        moduli = ({"shear_modulus": cal.pendulum_from_csv(pendulum, i0, r_value, i0_err, r_error)}
                  if pendulum else {"poisson_ratio": base.poisson_ratio})
    with file_option("--decay", decay):
        damping = (decay_damping(decay, decay_length, i0, float(density), r_value) if decay
                   else base.twist_damping)
    calibration = cal.calibrate_material(rod_length, radius, density, youngs, twist_damping=damping,
                                         critical_stress=base.critical_stress,
                                         min_fragment_length=base.min_fragment_length, **moduli)
    table = calibration.table()
    payload = {"constants": {name: {"value": float(row["value"]), "stderr": float(row["stderr"]),
                                    "unit": row["unit"]} for name, row in table.iterrows()}}
    with feedback_for(ctx, as_json) as feedback, file_option("--trials", trials):
        if trials:
            note_compiling(feedback)
        mapped = cal.import_trials(trials, calibration.material) if trials else None
    if mapped is not None:
        payload["trials"] = mapped.to_dict(orient="records")
    weibull = None
    if strengths:
        with file_option("--strengths", strengths):
            weibull = cal.strengths_from_csv(strengths, strength_reference(strengths, strength_length, rod_length))
        payload["weibull"] = weibull.summary()
    if output:
        payload["files"] = write_calibration(table, mapped, output)
    if as_json:
        emit(payload, True, "")
        return
    from rich.console import Console

    console = Console()
    for name, est in calibration.estimates.items():
        console.print(f"{name:>24}: {est}")
    if mapped is not None:
        console.print(mapped.to_string(index=False))
    if weibull is not None:
        console.print(f"{'weibull_modulus':>24}: {weibull.modulus}")
        at = (f"{weibull.reference_length:g} m" if math.isfinite(weibull.reference_length)
              else "the specimens' length (the file has no 'length' column)")
        console.print(f"{'weibull_scale [Pa]':>24}: {weibull.scale} at {at}")


def strength_reference(strengths: Path, strength_length: str | None, rod_length: float) -> float | None:
    """The length [m] whose Weibull scale is reported: --strength-length, else the rod length, where
    the strengths file has specimen lengths; None (the specimens' own) where it has none, and then
    UserError if --strength-length was given (a scale at a length needs the specimens' lengths)."""
    from ..studies import calibrate as cal

    if "length" not in cal.read_strengths(strengths):
        if strength_length is not None:
            raise UserError(f"--strength-length needs the specimens' lengths: {str(strengths)!r} has no column "
                            "'length [cm]', so its Weibull scale is that of the specimens' own length; add "
                            "the column, or drop --strength-length")
        return None
    if strength_length is None:
        return rod_length
    value = parse_quantity(strength_length, "length", "--strength-length")
    if not value > 0.0:
        raise UserError(f"--strength-length must be > 0, got {strength_length!r}")
    return value


@contextmanager
def file_option(option: str, path) -> Iterator[None]:
    """A bench file's ParameterErrors as UserErrors naming its option: one that names its 'path' (or
    the end conditions) with the option in its place, any other (a column, a row) after the option and
    the file (path None: no file given, nothing to name)."""
    try:
        with named_options({"path": option, "end_conditions": "--end-conditions"}):
            yield
    except ParameterError as err:
        if path is None or str(err).startswith("--"):  # no file, or an option's own message
            raise
        raise UserError(f"{option} {str(path)!r}: {err}") from None


def refuse_unused(*pairs: tuple) -> None:
    """UserError for the first (option, value, needed option(s), their value) whose option is given
    without what it acts on (it would be ignored)."""
    for option, value, needed, needed_value in pairs:
        if value is not None and needed_value is None:
            raise UserError(f"{option} acts only with {needed}: give {needed}, or drop {option}")


def decay_damping(decay: Path, decay_length: str | None, inertia: float, density: float,
                  radius: float) -> float:
    """The twist damping b [1/s] of a pendulum decay run (CSV) of a rod decay_length long."""
    from ..studies import calibrate as cal

    if decay_length is None:
        raise UserError("--decay-length is required with --decay (e.g. '20cm')")
    fit = cal.decay_from_csv(decay)
    return cal.twist_damping_from_pendulum(
        fit, inertia, density, radius, parse_quantity(decay_length, "length", "--decay-length"))


#: the header with which calibrate's constants.csv starts (how a folder of an earlier version, with no record, is known)
CONSTANTS_HEADER = "constant,value,stderr,"


def calibration_files(with_trials: bool) -> tuple[str, ...]:
    """The files calibrate --output writes."""
    return ("trials_kappa.csv", "constants.csv") if with_trials else ("constants.csv",)


def calibration_folder_rules(output: Path) -> dict:
    """How --output is checked (io.folders): beside other files, never over one rodbreak did not
    write; a folder without rodbreak's record is an earlier calibrate's only if its constants.csv
    starts with CONSTANTS_HEADER."""
    try:
        with open(Path(output) / "constants.csv", encoding="utf-8") as fh:
            ours = fh.readline().startswith(CONSTANTS_HEADER)
    except (OSError, UnicodeDecodeError):
        ours = False
    return dict(force=True, force_flag=None, option="--output", required=("constants.csv",),
                legacy_names=("constants.csv", "trials_kappa.csv") if ours else ())


def check_calibration_folder(output: Path, with_trials: bool) -> None:
    """UserError, before any fit or trial, where --output cannot take the calibration files (io.folders)."""
    from ..output.io.folders import check_output_folder

    check_output_folder(output, calibration_files(with_trials), **calibration_folder_rules(output))


def write_calibration(table, trials, output: Path) -> list[str]:
    """trials_kappa.csv (if trials) and constants.csv into output, all or none (io.folders.output_folder);
    their paths."""
    from ..output import io
    from ..output.io.folders import output_folder

    names = calibration_files(trials is not None)
    with output_folder(output, names, **calibration_folder_rules(output)) as work:
        if trials is not None:
            io.write_table(trials, work / "trials_kappa.csv")
        io.write_table(table.reset_index(names="constant"), work / "constants.csv")
    return [str(output / name) for name in names]
