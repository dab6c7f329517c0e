"""The settings of the commands: each one's kind of quantity, default and help; TOML config files;
and their values in SI, command-line values over config values over defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional

from ..material import Material, preset
from ..units import UserError, parse_integer, parse_setting

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class Setting:
    """One setting of a command: its kind of quantity (units.DIMENSIONS, 'int', 'str', 'bool'),
    default, help (meaning, unit, an example), its default as --help shows it (shown; else the
    default itself), its placeholder there (metavar; else the kind's, METAVARS), and whether it is a
    list (listed: the flag takes a comma list, a config file a TOML array as well)."""

    kind: str
    default: object = None
    help: str = ""
    shown: str = ""
    metavar: str = ""
    listed: bool = False


#: the placeholder of each kind of setting in --help
METAVARS = {"length": "LENGTH", "angle": "ANGLE", "speed": "SPEED", "stress": "STRESS",
            "density": "DENSITY", "time": "TIME", "rate": "RATE", "dimensionless": "RATIO",
            "mass": "MASS", "moment_of_inertia": "INERTIA", "frequency": "FREQUENCY", "curvature": "CURVATURE",
            "int": "N", "elements": "N", "str": "NAME", "bool": ""}


def _preset(field: str, unit: str, scale: float) -> str:
    """The default of a material constant in --help: the preset's, with spaghetti's value in unit
    (scale: the unit's size in SI)."""
    value = f"{getattr(preset('spaghetti'), field) / scale:.4g}".replace("e+0", "e")
    return f"from --material, {value}{' ' + unit if unit else ''} for spaghetti"


MATERIAL_SETTINGS = {
    "material": Setting("str", "spaghetti", "material preset (the constants below override its values)",
                        metavar="NAME"),
    "length": Setting("length", None, "rod length L, e.g. 24cm", _preset("length", "cm", 1e-2)),
    "radius": Setting("length", None, "rod radius r, e.g. 0.7mm", _preset("radius", "mm", 1e-3)),
    "density": Setting("density", None, "density rho, e.g. 1.5g/cm^3", _preset("density", "g/cm^3", 1e3)),
    "youngs-modulus": Setting("stress", None, "Young's modulus E, e.g. 3.8GPa",
                              _preset("youngs_modulus", "GPa", 1e9), "MODULUS"),
    "poisson-ratio": Setting("dimensionless", None, "Poisson's ratio nu in (-1, 0.5], e.g. 0.3",
                             _preset("poisson_ratio", "", 1.0)),
    "twist-damping": Setting("rate", None, "twist damping b of Eq. 1b, e.g. '1.68e4 1/s'",
                             _preset("twist_damping", "1/s", 1.0)),
    "critical-stress": Setting("stress", None, "critical stress sigma_c, e.g. 19MPa",
                               _preset("critical_stress", "MPa", 1e6)),
    "min-fragment-length": Setting("length", None, "minimum fragment length lambda: no crack leaves a "
                                   "shorter piece, e.g. 3cm", _preset("min_fragment_length", "cm", 1e-2)),
}


CASCADE_SETTINGS = {
    "elements": Setting("elements", "auto", "number of rod elements N, or auto: the smallest mesh the "
                        "cascade is converged on (the paper model: 50)", metavar="N"),
    "fracture-model": Setting("str", "dynamic", "dynamic (a crack starts after an incubation time and "
                              "cuts the section at a finite speed; converges with the mesh) or paper "
                              "(instantaneous, at the paper's 50 elements)", metavar="MODEL"),
    "crack-speed": Setting("speed", None, "dynamic model: speed at which a crack cuts the section, "
                           "e.g. 450m/s", "half the Rayleigh wave speed"),
    "incubation-time": Setting("time", None, "dynamic model: incubation time, over which the stress is "
                               "averaged before a crack starts, e.g. 10us", "10 us"),
    "criterion": Setting("str", "paper", "stress criterion: paper (Eq. 2), von_mises (Eq. 4) or "
                         "principal (Eq. 5)", metavar="CRITERION"),
    "seed": Setting("int", None, "random seed of the strength and shape disorder, an integer >= 0",
                    "a fresh random draw", "SEED"),
    "strength-disorder": Setting("dimensionless", 0.0, "relative spread of sigma_c along the rod, "
                                 "0 to 0.3, e.g. 2percent or 0.02", "0"),
    "weibull-modulus": Setting("dimensionless", None, "Weibull modulus m of the joint strengths, instead "
                               "of --strength-disorder: the weakest joint of the rod has scale sigma_c, a "
                               "segment of length l scale sigma_c (l / L)^(-1/m), 1 to 200, e.g. 6", "none: no Weibull "
                               "strength", "MODULUS"),
    "shape-disorder": Setting("length", 0.0, "RMS amplitude of a smooth shape imperfection, relaxed to "
                              "equilibrium before the fracture test, e.g. 0.1mm", "0 m"),
    "duration": Setting("time", 2e-3, "time limit of the cascade, e.g. 1ms; beyond --cascade-window the run "
                        "goes on and reports the cracks after the window apart (late_fractures)", "2 ms"),
    "cascade-window": Setting("time", 2e-3, "the cascade: what breaks within this time after the first "
                              "crack (its fragments and events; later cracks are late_fractures), e.g. 1ms",
                              "2 ms"),
    "dt": Setting("time", None, "time step, e.g. 50ns", "auto: 0.8 of the stability limit, at most 1 us"),
    "sample-interval": Setting("time", 1e-5, "time between two samples of the history, e.g. 50us",
                               "10 us"),
    "free-fragments": Setting("bool", False, "let broken-off fragments move (--free-fragments) or "
                              "freeze them where they broke off (--frozen-fragments)", "frozen-fragments"),
}


#: --critical-stress of the commands that predict the fracture point with it
PREDICT_HELP = ("predict: bend until the peak stress reaches the critical stress sigma_c (with "
                "--strength-disorder or --weibull-modulus: until a joint's stress reaches its own strength, "
                "drawn at the scale sigma_c), unless --end-distance replays a measured trial, e.g. 19MPa")


RUN_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw imposed by the rotary stages, e.g. 270deg or 0.75turn",
                     "0 deg"),
    "end-distance": Setting("length", None, "replay: the end-to-end distance D at which the rod broke, "
                            "e.g. 18cm", "none: predict with --critical-stress"),
    **MATERIAL_SETTINGS, **CASCADE_SETTINGS,
    "critical-stress": replace(MATERIAL_SETTINGS["critical-stress"], help=PREDICT_HELP),
}


SHAPE_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw, e.g. 270deg", "0 deg"),
    "end-distance": Setting("length", None, "end-to-end distance D (required), e.g. 18cm"),
    "elements": Setting("elements", "auto", "number of rod elements N, or auto: the cascade's "
                        "converged mesh", metavar="N"),
    "criterion": Setting("str", "paper", "stress criterion of the reported peak stress: paper, "
                         "von_mises or principal", metavar="CRITERION"),
    **{k: v for k, v in MATERIAL_SETTINGS.items() if k not in ("min-fragment-length",)},
}


CONVERGE_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw, e.g. 300deg", "0 deg"),
    "end-distance": RUN_SETTINGS["end-distance"],
    "levels": Setting("str", None, "comma list of increasing element counts, e.g. 100,200,400,800",
                      "auto/4, auto/2, auto, 2 auto", "LIST", listed=True),
    "fracture-model": CASCADE_SETTINGS["fracture-model"],
    "crack-speed": CASCADE_SETTINGS["crack-speed"],
    "incubation-time": CASCADE_SETTINGS["incubation-time"],
    "criterion": CASCADE_SETTINGS["criterion"],
    "duration": replace(CASCADE_SETTINGS["duration"], help=(
        "time limit of each level's cascade, e.g. 1ms; the levels compare the cracks within the 2 ms "
        "cascade window after the first")),
    **MATERIAL_SETTINGS,
    "critical-stress": replace(MATERIAL_SETTINGS["critical-stress"], help=PREDICT_HELP),
}


#: --config of the commands that read settings from a TOML file
CONFIG_HELP = ("TOML file with any of the settings below, named as the options without the dashes, "
               "e.g. end-distance = \"18 cm\"; an option given on the command line wins")
#: --json of every command
JSON_HELP = ("print the result as one JSON object on stdout; stderr then carries no plain progress "
             "lines (a terminal still shows the bars)")


def help_text(text: str, default: str = "") -> str:
    """An option's help for --help: text (printed as written, rich markup escaped) and its default."""
    from rich.markup import escape

    return escape(text) + (f" [dim]{escape(f'[default: {default}]')}[/dim]" if default else "")


def default_text(setting: Setting) -> str:
    """A setting's default as --help shows it."""
    if setting.shown:
        return setting.shown
    return "" if setting.default is None else str(setting.default)


def option(spec: dict[str, Setting], name: str, *flags: str):
    """The typer option of a setting (value None unless given, so that a config file can set it):
    its help, default and metavar from the setting."""
    import typer

    setting = spec[name]
    parser = integer_parser(f"--{name}") if setting.kind == "int" else None
    return typer.Option(None, *flags, help=help_text(setting.help, default_text(setting)),
                        metavar=setting.metavar or METAVARS[setting.kind], show_default=False, parser=parser)


def integer_parser(flag: str) -> Callable[[str], int]:
    """The parser of an integer option (typer's parser=): the text read exactly as the input layer
    reads integers (units.parse_integer: no '1_0' read as 10, no '1,0'), else a UserError naming flag."""
    def parse(text: str) -> int:
        try:
            return parse_integer(text, flag)
        except ValueError as exc:
            raise UserError(str(exc)) from None

    return parse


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
    """Settings in SI: command-line values (given: one per setting, by option name: end_distance)
    over config values over defaults; unknown config keys are errors."""
    names = {name.replace("-", "_") for name in spec}
    if set(given) != names:
        raise TypeError(f"options given {sorted(set(given) - names)} and missing {sorted(names - set(given))}")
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
    """One setting's value as the Python object the API wants (SI float, int, str, bool); a TOML
    array for a listed setting as the list of its values (the command reads a string's comma list)."""
    if setting.listed and isinstance(value, list):
        return [parse_setting(item, setting.kind, f"--{name}") for item in value]
    return parse_setting(value, setting.kind, f"--{name}")


def material_from(settings: dict) -> Material:
    """The Material named by the settings, with any constants overridden."""
    changes = {key.replace("-", "_"): settings[key] for key in MATERIAL_SETTINGS
               if key != "material" and settings.get(key) is not None}
    return preset(settings["material"], **changes)


def model_from(settings: dict):
    """The fracture model named by the settings."""
    from ..fracture import fracture_model

    return fracture_model(settings.get("fracture-model"), crack_speed=settings.get("crack-speed"),
                          incubation_time=settings.get("incubation-time"))
