"""The `rodbreak` command: a thin shell over the Python API, units parsed with pint at the edge.

Errors in what the user gave (a bad value, unit, config key or file) print one line and exit
with code 2; --verbose shows the traceback as well.
"""

from __future__ import annotations

import json
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import typer

from .material import ParameterError, preset
from .units import parse_integer, parse_quantity, require_scalar, shown

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Simulate and analyse fracture cascades in brittle elastic rods.")

STATE = {"verbose": False}


class UserError(Exception):
    """Something the user gave is wrong: shown as one line, exit code 2."""


@dataclass(frozen=True)
class Setting:
    """One setting of a command: its kind of quantity (units.DIMENSIONS, 'int', 'str', 'bool'), default, help."""

    kind: str
    default: object = None
    help: str = ""


MATERIAL_SETTINGS = {
    "material": Setting("str", "spaghetti", "material preset"),
    "length": Setting("length", None, "rod length L"),
    "radius": Setting("length", None, "rod radius r"),
    "density": Setting("density", None, "density rho"),
    "youngs-modulus": Setting("stress", None, "Young's modulus E"),
    "poisson-ratio": Setting("dimensionless", None, "Poisson's ratio nu in (-1, 0.5]"),
    "twist-damping": Setting("rate", None, "twist damping b of Eq. 1b"),
    "critical-stress": Setting("stress", None, "critical stress sigma_c (predict mode)"),
    "min-fragment-length": Setting("length", None, "minimum fragment length lambda"),
}

CASCADE_SETTINGS = {
    "elements": Setting("elements", "auto", "number of rod elements, or auto (converged)"),
    "fracture-model": Setting("str", "dynamic", "dynamic (converged) or paper (instantaneous)"),
    "crack-speed": Setting("speed", None, "crack speed of the dynamic model (half the Rayleigh speed)"),
    "incubation-time": Setting("time", None, "incubation time of the dynamic model (10 us)"),
    "criterion": Setting("str", "paper", "stress criterion: paper, von_mises, principal"),
    "seed": Setting("int", None, "random seed for disorder"),
    "strength-disorder": Setting("dimensionless", 0.0, "relative spread of sigma_c along the rod"),
    "shape-disorder": Setting("length", 0.0, "RMS of a smooth shape imperfection, relaxed to equilibrium before the fracture test"),
    "duration": Setting("time", 2e-3, "cascade time limit"),
    "dt": Setting("time", None, "time step (auto: 0.8 of the stability limit, at most 1 us)"),
    "sample-interval": Setting("time", 1e-5, "sampling interval of the history"),
    "free-fragments": Setting("bool", False, "let broken-off fragments move (default: frozen)"),
}

RUN_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw imposed by the rotary stages"),
    "end-distance": Setting("length", None, "end-to-end distance at fracture (replay mode)"),
    **MATERIAL_SETTINGS, **CASCADE_SETTINGS,
}

SHAPE_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw"),
    "end-distance": Setting("length", None, "end-to-end distance D"),
    "elements": Setting("elements", "auto", "number of rod elements, or auto (the cascade's mesh)"),
    "criterion": Setting("str", "paper", "stress criterion"),
    **{k: v for k, v in MATERIAL_SETTINGS.items() if k not in ("min-fragment-length",)},
}


def load_config(path: Optional[Path]) -> dict:
    """A TOML config file as a dict (data only, never executed); {} without a path."""
    if path is None:
        return {}
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise UserError(f"config file not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"config file {path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:  # binary or not UTF-8 (TOML is UTF-8 text)
        raise UserError(f"config file {path} is not UTF-8 text (byte {exc.start}), so not TOML") from None
    except (ValueError, RecursionError) as exc:  # e.g. an integer beyond Python's 4300 digits
        raise UserError(f"config file {path} is not valid TOML: {exc}") from None
    config, keys = {}, {}
    for key, value in data.items():
        name = str(key).replace("_", "-")
        if name in config:
            raise UserError(f"config file {path}: {keys[name]!r} and {key!r} are the same setting; give it once")
        config[name], keys[name] = value, key
    return config


def resolve(spec: dict[str, Setting], given: dict, config: dict) -> dict:
    """Settings in SI: command-line values over config values over defaults; unknown config keys are errors."""
    unknown = sorted(set(config) - set(spec))
    if unknown:
        raise UserError(f"config: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(spec)}")
    out = {}
    for name, setting in spec.items():
        value = given.get(name.replace("-", "_"))
        if value is None:
            value = config.get(name, setting.default)
        out[name] = None if value is None else convert(name, setting, value)
    return out


def convert(name: str, setting: Setting, value) -> object:
    """One setting's value as the Python object the API wants (SI float, int, str, bool)."""
    label = f"--{name}"
    if setting.kind in ("str", "bool", "elements"):
        require_scalar(value, label, "a string" if setting.kind == "str" else "a single value")
    if setting.kind == "str":
        return str(value)
    if setting.kind == "bool":
        if isinstance(value, bool):
            return value
        raise UserError(f"{label} must be true or false, got {shown(value)}")
    if setting.kind == "elements":
        from .resolution import parse_elements

        try:
            return parse_elements(value)
        except ParameterError as exc:
            raise UserError(f"{label}: {exc}") from None
        except (ArithmeticError, ValueError, TypeError):  # inf, or an int too long to show
            raise UserError(f"{label} must be 'auto' or an integer >= 2, got {shown(value)}") from None
    if setting.kind == "int":
        return parse_integer(value, label)
    return parse_quantity(value, setting.kind, label)


def material_from(settings: dict):
    """The Material named by the settings, with any constants overridden."""
    changes = {key.replace("-", "_"): settings[key] for key in MATERIAL_SETTINGS
               if key != "material" and settings.get(key) is not None}
    return preset(settings["material"], **changes)


def emit(payload: dict, as_json: bool, title: str) -> None:
    """Print a result: JSON (machine-readable) or a readable table."""
    if as_json:
        from .io import json_ready

        typer.echo(json.dumps(json_ready(payload), allow_nan=False))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False)
    for key, value in payload.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            value = "\n".join(", ".join(f"{k}={_fmt(v)}" for k, v in item.items()) for item in value)
        elif isinstance(value, list):
            value = ", ".join(_fmt(v) for v in value)
        table.add_row(key, _fmt(value))
    Console().print(table)


def _fmt(value) -> str:
    """Short text of a value."""
    return f"{value:.6g}" if isinstance(value, float) else str(value)


# --- commands -----------------------------------------------------------------------------

Opt = typer.Option


@app.callback()
def _main(verbose: bool = Opt(False, "--verbose", "-v", help="show details (tracebacks) on errors")) -> None:
    """rodbreak: twist- and quench-controlled fracture of brittle rods (Heisser et al.)."""
    if verbose:
        STATE["verbose"] = True


@app.command()
def run(
    config: Optional[Path] = Opt(None, help="TOML file with any of the settings below"),
    twist: Optional[str] = Opt(None, help="total twist, e.g. '270deg'"),
    end_distance: Optional[str] = Opt(None, help="replay: end distance at fracture, e.g. '18cm'"),
    critical_stress: Optional[str] = Opt(None, help="predict: critical stress, e.g. '19MPa'"),
    min_fragment_length: Optional[str] = Opt(None, help="minimum fragment length, e.g. '3.6cm'"),
    elements: Optional[str] = Opt(None, help="number of elements, or 'auto' (default): the smallest converged mesh"),
    fracture_model: Optional[str] = Opt(None, help="'dynamic' (default, converges with the mesh) or 'paper' (instantaneous, 50 elements)"),
    crack_speed: Optional[str] = Opt(None, help="dynamic model: crack speed, e.g. '450m/s' (half the Rayleigh speed)"),
    incubation_time: Optional[str] = Opt(None, help="dynamic model: incubation time, e.g. '10us'"),
    material: Optional[str] = Opt(None, help="material preset (spaghetti)"),
    length: Optional[str] = Opt(None), radius: Optional[str] = Opt(None),
    density: Optional[str] = Opt(None), youngs_modulus: Optional[str] = Opt(None),
    poisson_ratio: Optional[str] = Opt(None), twist_damping: Optional[str] = Opt(None),
    criterion: Optional[str] = Opt(None, help="paper | von_mises | principal"),
    seed: Optional[int] = Opt(None), strength_disorder: Optional[str] = Opt(None),
    shape_disorder: Optional[str] = Opt(None), duration: Optional[str] = Opt(None),
    dt: Optional[str] = Opt(None), sample_interval: Optional[str] = Opt(None),
    free_fragments: Optional[bool] = Opt(None, "--free-fragments/--frozen-fragments"),
    output: Optional[Path] = Opt(None, help="folder for summary.json, trajectory.h5, VTK files, movie"),
    movie: bool = Opt(False, help="also write cascade.mp4 and cascade.gif into --output"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """One experiment: twist, bend until the first fracture (replay --end-distance or predict
    --critical-stress), then the cascade."""
    given = dict(locals())
    settings = resolve(RUN_SETTINGS, given, load_config(config))
    if settings["end-distance"] is not None and settings["critical-stress"] is not None:
        raise UserError("give --end-distance (replay a measured trial) or --critical-stress (predict), not both")
    if movie and output is None:
        raise UserError("--movie writes into the --output folder: give --output DIR as well")
    result = run_experiment(settings)
    summary = result.summary()
    amplitude, moved = summary["shape_disorder_m"], summary["shape_relaxation_m"]
    if amplitude and moved < 1e-3 * amplitude:
        typer.echo(f"rodbreak: note: the shape disorder relaxed back to the same equilibrium (it "
                   f"stays {moved:.2g} m from it): a naturally straight rod keeps no memory of "
                   "its shape, so shape disorder only selects between equilibria where several "
                   "exist; --strength-disorder breaks the mirror symmetry", err=True)
    if output is not None:
        summary["files"] = write_run_outputs(result, settings, output, movie)
    emit(summary, as_json, "rodbreak run")


def run_experiment(settings: dict):
    """The cascade of the settings' experiment (replay if end-distance is set, else predict)."""
    from .protocols import TwistThenBend

    mat = material_from(settings)
    options = {"duration": settings["duration"], "dt": settings["dt"],
               "sample_interval": settings["sample-interval"], "seed": settings["seed"],
               "strength_disorder": settings["strength-disorder"],
               "shape_disorder": settings["shape-disorder"],
               "freeze_fragments": not settings["free-fragments"]}
    replay = settings["end-distance"] is not None
    experiment = TwistThenBend(mat, twist=settings["twist"], end_distance=settings["end-distance"],
                               critical_stress=None if replay else settings["critical-stress"],
                               min_fragment_length=settings["min-fragment-length"],
                               n_elements=settings["elements"], criterion=settings["criterion"],
                               fracture_model=model_from(settings), cascade=options)
    return experiment.run()


def model_from(settings: dict):
    """The fracture model named by the settings."""
    from .fracture import fracture_model

    return fracture_model(settings.get("fracture-model"), crack_speed=settings.get("crack-speed"),
                          incubation_time=settings.get("incubation-time"))


def write_run_outputs(result, settings: dict, folder: Path, movie: bool) -> list[str]:
    """summary.json, trajectory.h5 and a VTK series (and movies) of a cascade into folder.

    The folder is built under a temporary name beside it and renamed when complete, so an
    interrupted run leaves no half-written folder (an existing folder is replaced only then)."""
    import shutil
    import tempfile

    from . import io

    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=folder.parent))
    try:
        names = ["summary.json", "trajectory.h5", "vtk/cascade.pvd"]
        io.dump_json(result.summary(), work / "summary.json")
        attrs = {f"cli_{key.replace('-', '_')}": value for key, value in settings.items()}
        io.save_trajectory(result, work / "trajectory.h5", seed=settings.get("seed"), attrs=attrs)
        io.write_vtk_series(result, work / "vtk" / "cascade.pvd")
        if movie:
            from .movie import write_movie

            for name in ("cascade.mp4", "cascade.gif"):
                write_movie(result, work / name)
                names.append(name)
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
            folder.rename(old / folder.name)
            work.rename(folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            work.rename(folder)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return [str(folder / name) for name in names]


@app.command()
def shape(
    config: Optional[Path] = Opt(None, help="TOML file with any of the settings below"),
    end_distance: Optional[str] = Opt(None, help="end-to-end distance, e.g. '18cm'"),
    twist: Optional[str] = Opt(None, help="total twist, e.g. '270deg'"),
    elements: Optional[str] = Opt(None, help="number of elements, or 'auto' (default): the cascade's converged mesh"),
    material: Optional[str] = Opt(None),
    length: Optional[str] = Opt(None), radius: Optional[str] = Opt(None),
    density: Optional[str] = Opt(None), youngs_modulus: Optional[str] = Opt(None),
    poisson_ratio: Optional[str] = Opt(None), twist_damping: Optional[str] = Opt(None),
    critical_stress: Optional[str] = Opt(None), criterion: Optional[str] = Opt(None),
    figure: Optional[Path] = Opt(None, help="write a figure of the shape (.png or .pdf)"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """The equilibrium of a rod twisted by --twist with its ends --end-distance apart."""
    from .statics import equilibrium

    settings = resolve(SHAPE_SETTINGS, dict(locals()), load_config(config))
    if settings["end-distance"] is None:
        raise UserError("--end-distance is required (e.g. '18cm')")
    mat = material_from(settings)
    n = settings["elements"]
    if n == "auto":
        from .resolution import resolve as resolution

        lam = mat.min_fragment_length if mat.min_fragment_length is not None else 0.03
        n = resolution(mat, lam).n_elements
    eq = equilibrium(mat, settings["end-distance"], settings["twist"], n_elements=n,
                     criterion=settings["criterion"])
    payload = {"kappa_max_per_m": eq.kappa_max, "end_distance_m": eq.end_distance,
               "twist_rad": eq.twist, "energy_j": eq.energy, "end_force_n": eq.end_force,
               "end_torque_n_m": eq.end_torque, "peak_stress_pa": eq.peak_stress,
               "iterations": eq.iterations, "residual": eq.residual, "n_elements": n,
               "critical_stress_pa": mat.critical_stress,
               "above_critical_stress": (None if mat.critical_stress is None
                                         else bool(eq.peak_stress >= mat.critical_stress))}
    if payload["above_critical_stress"]:
        typer.echo(f"rodbreak: note: the peak stress {eq.peak_stress:.4g} Pa is above sigma_c = "
                   f"{mat.critical_stress:.4g} Pa: a real rod would have broken before this shape",
                   err=True)
    if figure is not None:
        from .plots import plot_equilibrium, save_figure

        payload["files"] = [str(p) for p in _as_list(save_figure(plot_equilibrium(eq), figure))]
    emit(payload, as_json, "rodbreak shape")


def _as_list(value) -> list:
    """A value or a list of values as a list."""
    return list(value) if isinstance(value, (list, tuple)) else [value]


@app.command()
def calibrate(
    calipers: Optional[Path] = Opt(None, help="CSV of caliper diameters ('diameter [mm]')"),
    weighing: Optional[Path] = Opt(None, help="CSV of weighed samples ('length [cm]', 'mass [g]')"),
    buckling: Optional[Path] = Opt(None, help="CSV of Euler buckling ('length [cm]', 'mass [g]')"),
    end_conditions: str = Opt("pinned-pinned", help="buckling ends: pinned-pinned, fixed-free, fixed-fixed, fixed-pinned"),
    pendulum: Optional[Path] = Opt(None, help="CSV of torsion-pendulum lengths and periods/frequencies"),
    decay: Optional[Path] = Opt(None, help="CSV of a pendulum decay ('time [s]', 'angle [deg]')"),
    inertia: Optional[str] = Opt(None, help="pendulum moment of inertia I_0, e.g. '2e-6 kg*m^2'"),
    inertia_error: Optional[str] = Opt(None, help="its standard error"),
    decay_length: Optional[str] = Opt(None, help="rod length of the decay run, e.g. '20cm'"),
    trials: Optional[Path] = Opt(None, help="CSV of fracture trials (twist, end_distance, fragments, speed)"),
    material: str = Opt("spaghetti", help="preset for the constants not measured"),
    length: Optional[str] = Opt(None, help="rod length of the experiments (default: the preset's)"),
    output: Optional[Path] = Opt(None, help="folder for constants.csv and trials_kappa.csv"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """Material constants from bench data, with propagated uncertainties; trials mapped to kappa_c."""
    from . import calibrate as cal
    from . import io

    base = preset(material)
    rod_length = base.length if length is None else parse_quantity(length, "length", "--length")
    radius = cal.radius_from_csv(calipers) if calipers else base.radius
    r_value = float(radius)
    r_error = radius.stderr if isinstance(radius, cal.Estimate) else 0.0
    density = cal.density_from_csv(weighing, r_value, r_error) if weighing else base.density
    youngs = (cal.buckling_from_csv(buckling, r_value, r_error, end_conditions) if buckling
              else base.youngs_modulus)
    needs_inertia = pendulum is not None or decay is not None
    if needs_inertia and inertia is None:
        raise UserError("--inertia is required with --pendulum or --decay (e.g. '2e-6 kg*m^2')")
    i0 = parse_quantity(inertia, "moment_of_inertia", "--inertia") if inertia else None
    i0_err = parse_quantity(inertia_error, "moment_of_inertia", "--inertia-error") if inertia_error else 0.0
    moduli = ({"shear_modulus": cal.pendulum_from_csv(pendulum, i0, r_value, i0_err, r_error)}
              if pendulum else {"poisson_ratio": base.poisson_ratio})
    damping = base.twist_damping
    if decay:
        if decay_length is None:
            raise UserError("--decay-length is required with --decay (e.g. '20cm')")
        fit = cal.decay_from_csv(decay)
        damping = cal.twist_damping_from_pendulum(
            fit, i0, float(density), r_value, parse_quantity(decay_length, "length", "--decay-length"))
    calibration = cal.calibrate_material(rod_length, radius, density, youngs, twist_damping=damping,
                                         critical_stress=base.critical_stress,
                                         min_fragment_length=base.min_fragment_length, **moduli)
    table = calibration.table()
    payload = {"constants": {name: {"value": float(row["value"]), "stderr": float(row["stderr"]),
                                    "unit": row["unit"]} for name, row in table.iterrows()}}
    files = []
    if trials:
        mapped = cal.import_trials(trials, calibration.material)
        payload["trials"] = mapped.to_dict(orient="records")
        if output:
            output.mkdir(parents=True, exist_ok=True)
            files.append(str(io.write_table(mapped, output / "trials_kappa.csv")))
    if output:
        output.mkdir(parents=True, exist_ok=True)
        files.append(str(io.write_table(table.reset_index(names="constant"), output / "constants.csv")))
        payload["files"] = files
    if as_json:
        emit(payload, True, "")
    else:
        from rich.console import Console

        console = Console()
        for name, est in calibration.estimates.items():
            console.print(f"{name:>24}: {est}")
        if trials:
            console.print(mapped.to_string(index=False))


#: unit kind of each setting a sweep point may carry (protocols.run_point's keys)
POINT_KINDS = {
    "twist": "angle", "end_distance": "length", "sigma_c": "stress", "speed": "speed",
    "min_fragment_length": "length", "length": "length", "radius": "length", "density": "density",
    "youngs_modulus": "stress", "poisson_ratio": "dimensionless", "twist_damping": "rate",
    "critical_stress": "stress", "duration": "time", "dt": "time",
    "strength_disorder": "dimensionless", "shape_disorder": "length", "lambda0": "length",
    "v0": "speed", "lead_periods": "dimensionless", "n_elements": "elements", "criterion": "str",
    "material": "str", "freeze_fragments": "bool", "fracture_model": "str", "crack_speed": "speed",
    "incubation_time": "time",
}
SWEEP_SECTIONS = ("protocol", "samples", "seed", "grid", "fixed", "distributions")
#: sweep-setting kinds that are not quantities (no units, no 'start:stop:count' ranges)
PLAIN_KINDS = ("str", "bool", "int", "elements")


def _point_value(name: str, value):
    """One sweep setting in SI (units parsed with pint)."""
    if name not in POINT_KINDS:
        raise UserError(f"sweep config: unknown setting {name!r}; valid: {', '.join(POINT_KINDS)}")
    kind = POINT_KINDS[name]
    if kind in PLAIN_KINDS:
        return convert(name, Setting(kind), value)
    return parse_quantity(value, kind, name)


def _config_table(config: dict, section: str) -> dict:
    """A [section] of a sweep config as {setting: value} (dashes as underscores); UserError unless a table."""
    table = config.get(section, {})
    if not isinstance(table, dict):
        raise UserError(f"sweep config: {section} must be a table ([{section}] followed by name = value "
                        f"lines), got {section} = {shown(table)}")
    out = {}
    for key, value in table.items():
        name = str(key).replace("-", "_")
        if name in out:
            raise UserError(f"sweep config: [{section}] sets {name} twice; give it once")
        out[name] = value
    return out


def _config_integer(config: dict, name: str, default: int, low: int) -> int:
    """A top-level integer of a sweep config (samples, seed): UserError unless an integer >= low."""
    value = config.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value < 2 ** 63:
        raise UserError(f"sweep config: {name} must be an integer >= {low}, got {shown(value)}")
    return value


def _axis_size(name: str, values) -> int:
    """How many values a [grid] entry gives, without building them ('a:b:n' gives n)."""
    if isinstance(values, list):
        return len(values)
    if not isinstance(values, str) or POINT_KINDS.get(name, "str") in PLAIN_KINDS:
        return 1
    parts = values.strip().split(":")
    if len(parts) == 3:
        count = parts[2].strip()
        if count.isdigit():
            return int(count) if len(count) < 19 else 10 ** 19
        return 1  # parse_range reports the bad count
    return max(1, sum(1 for part in values.split(",") if part.strip()))


def _describe(point: dict, names) -> str:
    """' (name=value, ...)' of a point's varying settings, or '' when none vary."""
    parts = [f"{k}={point[k]:.6g}" if isinstance(point[k], float) else f"{k}={point[k]}"
             for k in names if k in point]
    return f" ({', '.join(parts)})" if parts else ""


def sweep_points(config: dict) -> list[dict]:
    """The points of a sweep config: protocol, [grid] axes (lists or 'a:b:n' ranges), [fixed]
    settings, samples per grid point with [distributions] (normal/lognormal/uniform/fixed) and a seed.

    The whole config is checked before any point is built or run: the sections' types, samples
    (an integer >= 1) and seed (>= 0), the protocol, the number of points (at most
    sweep.MAX_POINTS, estimated before the grid is built) and every distinct point's settings
    (protocols.validate_point: the material, the protocol's required settings, ranges);
    UserError naming the first problem."""
    import math

    from .protocols import PROTOCOLS, validate_point
    from .sweep import check_point_count, ensemble_points, grid_points
    from .units import parse_range

    config = {str(k).replace("-", "_"): v for k, v in config.items()}
    unknown = sorted(set(config) - set(SWEEP_SECTIONS))
    if unknown:
        raise UserError(f"sweep config: unknown key(s) {', '.join(unknown)}; valid: {', '.join(SWEEP_SECTIONS)}")
    protocol = config.get("protocol", "twist")
    if not isinstance(protocol, str) or protocol not in PROTOCOLS:
        raise UserError(f"sweep config: protocol must be one of {', '.join(map(repr, PROTOCOLS))}, "
                        f"got {shown(protocol)}")
    samples = _config_integer(config, "samples", 1, 1)
    seed = _config_integer(config, "seed", 0, 0)
    grid, fixed = _config_table(config, "grid"), _config_table(config, "fixed")
    distribution_specs = _config_table(config, "distributions")
    both = sorted(set(grid) & set(fixed))
    if both:
        raise UserError(f"sweep config: {', '.join(both)} in both [grid] and [fixed]; give each setting once")
    ensemble = samples > 1 or bool(distribution_specs)
    sizes = {name: _axis_size(name, values) for name, values in grid.items()}
    detail = " x ".join([f"{n} {name}" for name, n in sizes.items()] + ([f"{samples} samples"] if ensemble else []))
    try:
        check_point_count(math.prod(sizes.values()) * (samples if ensemble else 1), detail)
    except ParameterError as exc:
        raise UserError(f"sweep config: {exc}") from None
    axes = {"protocol": [protocol]}
    for name, values in grid.items():
        if isinstance(values, str) and POINT_KINDS.get(name, "str") not in PLAIN_KINDS:
            axes[name] = parse_range(values, POINT_KINDS[name], name)
        else:
            axes[name] = [_point_value(name, v) for v in (values if isinstance(values, list) else [values])]
    for name, value in fixed.items():
        axes[name] = [_point_value(name, value)]
    points = grid_points(**axes)
    distributions = {}
    for name, spec in distribution_specs.items():
        if not isinstance(spec, list) or not spec:
            raise UserError(f"sweep config: distribution of {name} must be a list like ['normal', mean, sd]")
        distributions[name] = (str(spec[0]), *(_point_value(name, v) for v in spec[1:]))
    if ensemble:
        points = ensemble_points(points, samples, seed, distributions)
    varying = [name for name in grid if sizes[name] > 1] + sorted(distributions) + (["sample"] if ensemble else [])
    checked = set()
    for point in points:  # each distinct setting once (ensemble samples differ only in their seed)
        signature = json.dumps({k: v for k, v in point.items() if k not in ("index", "sample", "seed")},
                               sort_keys=True, default=str)
        if signature in checked:
            continue
        checked.add(signature)
        try:
            validate_point(point)
        except ParameterError as exc:
            raise UserError(f"sweep config: point {point['index']}{_describe(point, varying)}: {exc}") from None
    return points


@app.command()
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
    from .sweep import run_sweep, saved_points

    try:
        points = sweep_points(load_config(config))
        table = run_sweep("rodbreak.protocols:run_point", points, out, workers=workers,
                          scheduler=scheduler, progress=not as_json, retry_errors=retry_errors)
    except KeyboardInterrupt:
        done, total = saved_points(out)
        typer.echo(f"rodbreak: interrupted: {done} of {total} points are saved in {out}; rerun the same "
                   "command to resume" if total else "rodbreak: interrupted before any point ran", err=True)
        raise SystemExit(130) from None
    ok = table["status"] == "ok"
    failed = table.loc[table["status"] == "error", "error"]
    payload = {"points": len(table), "ok": int(ok.sum()), "errors": len(failed),
               "table": str(out / "results.csv"), "mean_fragments": float(table.loc[ok, "n_fragments"].mean())
               if ok.any() else None}
    emit(payload, as_json, "rodbreak sweep")
    if len(failed):
        first = (str(failed.iloc[0]).strip().splitlines() or ["unknown error"])[0]
        first = first if len(first) <= 200 else first[:197] + "..."
        typer.echo(f"rodbreak: {len(failed)} of {len(table)} points failed (first: {first}); "
                   f"rerun with --retry-errors to run them again (table: {out / 'results.csv'})", err=True)
        raise SystemExit(1)


@app.command("phase-diagram")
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
    from .reproduce import phase_diagram_experiment
    from .units import parse_range

    summary = phase_diagram_experiment(
        out, parse_range(twist, "angle", "--twist"), parse_range(end_distance, "length", "--end-distance"),
        min_fragment_length=parse_quantity(min_fragment_length, "length", "--min-fragment-length"),
        samples=_at_least_one("--samples", samples), strength_disorder=strength_disorder, seed=seed,
        material=material, workers=workers, scheduler=scheduler, progress=not as_json,
        fracture_model=fracture_model)
    emit(summary, as_json, "rodbreak phase-diagram")


@app.command()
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
    from .reproduce import quench_experiment
    from .units import parse_range

    summary = quench_experiment(out, parse_range(speeds, "speed", "--speeds"),
                                samples=_at_least_one("--samples", samples),
                                strength_disorder=strength_disorder, seed=seed, material=material,
                                workers=workers, scheduler=scheduler, progress=not as_json,
                                fracture_model=fracture_model)
    emit(summary, as_json, "rodbreak quench")


@app.command()
def reproduce(
    out: Path = Opt(Path("rodbreak-paper"), "--out", help="output folder (rerun to resume)"),
    full: bool = Opt(False, "--full", help="the paper's sample sizes (long) instead of the quick set"),
    workers: Optional[int] = Opt(None), scheduler: Optional[str] = Opt(None),
    as_json: bool = Opt(False, "--json"),
) -> None:
    """The paper's figures: phase diagram, critical ellipse, cascades and movies, quench scaling."""
    from .reproduce import reproduce as run_all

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


CONVERGE_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw"),
    "end-distance": Setting("length", None, "replay: end distance at fracture"),
    "levels": Setting("str", None, "comma list of element counts (default: auto / 4, / 2, x 1, x 2)"),
    "fracture-model": CASCADE_SETTINGS["fracture-model"],
    "crack-speed": CASCADE_SETTINGS["crack-speed"],
    "incubation-time": CASCADE_SETTINGS["incubation-time"],
    "criterion": CASCADE_SETTINGS["criterion"],
    "duration": CASCADE_SETTINGS["duration"],
    **MATERIAL_SETTINGS,
}


@app.command()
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
    from .convergence import converge_cascade, plot_convergence

    settings = resolve(CONVERGE_SETTINGS, dict(locals()), load_config(config))
    ladder = None
    if settings["levels"] is not None:
        try:
            ladder = [int(x) for x in str(settings["levels"]).split(",") if x.strip()]
        except ValueError:
            raise UserError(f"--levels must be a comma list of integers, got {settings['levels']!r}") from None
    mat = material_from(settings)
    replay = settings["end-distance"] is not None
    report = converge_cascade(mat, settings["twist"], end_distance=settings["end-distance"],
                              critical_stress=None if replay else settings["critical-stress"],
                              min_fragment_length=settings["min-fragment-length"], levels=ladder,
                              fracture_model=model_from(settings), criterion=settings["criterion"],
                              duration=settings["duration"])
    payload = report.summary()
    if out is not None:
        from . import io
        from .plots import save_figure

        out.mkdir(parents=True, exist_ok=True)
        table = out / "convergence.csv"
        with io.atomic_write(table, "w") as fh:
            report.table().to_csv(fh, index=False)
        report_path = io.dump_json(payload, out / "convergence.json")
        figure = _as_list(save_figure(plot_convergence(report), out / "convergence.png"))
        payload["files"] = [str(table), str(report_path)] + [str(p) for p in figure]
    if as_json:
        emit(payload, True, "")
        return
    print_convergence(report)
    for path in payload.get("files", []):
        typer.echo(path)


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


def _at_least_one(name: str, value: int) -> int:
    """An integer option (a sample count) that must be >= 1 and at most sweep.MAX_POINTS."""
    from .sweep import MAX_POINTS

    if value < 1:
        raise UserError(f"{name} must be an integer >= 1, got {value}")
    if value > MAX_POINTS:
        raise UserError(f"{name} must be at most {MAX_POINTS:,} (the limit of points per sweep), got {value:,}")
    return value


# --- entry point --------------------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    """Run the command line; user errors give one line on stderr and exit code 2."""
    from .dynamics import SimulationError
    from .statics import StaticsError

    import warnings

    def one_line(message, category, filename, lineno, file=None, line=None):
        typer.echo(f"rodbreak: warning: {str(message).splitlines()[0]}", err=True)

    argv = list(sys.argv[1:] if argv is None else argv)
    STATE["verbose"] = "--verbose" in argv or "-v" in argv  # before or after the subcommand
    if STATE["verbose"]:
        argv = [a for a in argv if a not in ("--verbose", "-v")] or ["--help"]
    try:
        with warnings.catch_warnings():
            warnings.showwarning = one_line
            code = app(args=argv, standalone_mode=False)
    except (UserError, ParameterError, StaticsError, SimulationError) as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))
    except SystemExit as exc:  # typer.Exit inside commands
        return int(exc.code or 0)
    except KeyboardInterrupt:  # Ctrl-C outside typer's own handling (e.g. while it starts)
        return _interrupted()
    except Exception as exc:  # click's usage errors (typer may vendor click) and the unexpected
        if hasattr(exc, "format_message") and isinstance(getattr(exc, "exit_code", None), int):
            if STATE["verbose"] and hasattr(exc, "show"):
                exc.show()  # the usage text as well
            return _usage_error(exc)
        if type(exc).__name__ == "Abort":
            return _interrupted()
        raise
    if code == 130:  # typer turns Ctrl-C (KeyboardInterrupt) into Exit(130) and returns its code
        return _interrupted()
    return int(code) if isinstance(code, int) else 0


def _usage_error(exc) -> int:
    """A command-line usage error (unknown option, wrong option type) as one line; click's exit code (2)."""
    context = getattr(exc, "ctx", None)
    where = (f" in {context.info_name}" if context is not None and context.parent is not None else "")
    message = " ".join(str(exc.format_message()).split())
    if message:  # (no arguments at all: the help was printed, nothing to add)
        typer.echo(f"rodbreak: error{where}: {message}; see --help", err=True)
    return int(exc.exit_code)


def _interrupted() -> int:
    """Ctrl-C: one line on stderr and exit code 130 (128 + SIGINT)."""
    typer.echo("rodbreak: interrupted; finished work is saved: rerun the same command to resume", err=True)
    return 130


def _fail(message: str) -> int:
    """Print an error line (and the traceback with --verbose); return exit code 2."""
    if STATE["verbose"]:
        traceback.print_exc()
    typer.echo(f"rodbreak: error: {message.splitlines()[0] if message else 'failed'}", err=True)
    return 2


__all__ = ["app", "main", "resolve", "RUN_SETTINGS", "SHAPE_SETTINGS"]
