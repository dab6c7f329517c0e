"""The settings of the commands: each one's kind of quantity, default and help, taken from the one
settings registry (experiments_registry.SETTINGS) under its option's name; TOML config files; and
their values in SI, command-line values over config values over defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Optional

from ..experiments.registry import SETTINGS, Setting
from ..model.material import Material, preset
from ..model.criteria import criteria_help
from ..model.units import UserError, parse_integer, parse_setting

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib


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


def option_name(name: str) -> str:
    """The command-line option (without the dashes) of a registered setting: Setting.option, else the
    name with dashes (n_elements is --elements, youngs_modulus --youngs-modulus)."""
    return SETTINGS[name].option or name.replace("_", "-")


def api_settings(settings: dict, names: tuple[str, ...]) -> dict:
    """The values of a command's settings (resolve's, by option) by their Python names (the API's)."""
    return {name: settings[option_name(name)] for name in names}


def options_of(*names: str, **shown: str) -> dict[str, Setting]:
    """The registered settings of names by their options (option_name), each with its --help default
    replaced where shown names it (by setting name)."""
    return {option_name(name): replace(SETTINGS[name], shown=shown[name]) if name in shown else SETTINGS[name]
            for name in names}


#: the material's constants: their --help defaults are spaghetti's (_preset: value, unit, the unit's size)
PRESET_SHOWN = {"length": ("cm", 1e-2), "radius": ("mm", 1e-3), "density": ("g/cm^3", 1e3),
                "youngs_modulus": ("GPa", 1e9), "poisson_ratio": ("", 1.0), "twist_damping": ("1/s", 1.0),
                "critical_stress": ("MPa", 1e6), "min_fragment_length": ("cm", 1e-2)}
MATERIAL_SETTINGS = options_of("material", *PRESET_SHOWN,
                               **{name: _preset(name, *unit) for name, unit in PRESET_SHOWN.items()})


CASCADE_SETTINGS = options_of("n_elements", "fracture_model", "crack_speed", "incubation_time", "criterion", "seed",
                              "strength_disorder", "weibull_modulus", "shape_disorder", "duration",
                              "cascade_window", "dt", "sample_interval", "free_fragments", "rod_model")


def typed_default(option: str) -> str:
    """A CASCADE_SETTINGS or MATERIAL_SETTINGS option's default as a command's text default (the
    table's, as --help shows it without spaces: '2ms', 'dynamic', 'spaghetti', 'auto')."""
    setting = {**MATERIAL_SETTINGS, **CASCADE_SETTINGS}[option]
    return (setting.shown or str(setting.default)).replace(" ", "") if setting.kind == "time" else str(setting.default)


#: --critical-stress of the commands that predict the fracture point with it
PREDICT_HELP = ("predict: bend until the peak stress reaches the critical stress sigma_c (with "
                "--strength-disorder or --weibull-modulus: until a joint's stress reaches its own strength, "
                "drawn at the scale sigma_c), unless --end-distance replays a measured trial, e.g. 19MPa")


RUN_SETTINGS = {
    **options_of("twist", "end_distance"), **MATERIAL_SETTINGS, **CASCADE_SETTINGS,
    "critical-stress": replace(MATERIAL_SETTINGS["critical-stress"], help=PREDICT_HELP),
}


SHAPE_SETTINGS = {
    "twist": Setting("angle", 0.0, "total twist Tw, e.g. 270deg", "0 deg"),
    "end-distance": Setting("length", None, "end-to-end distance D (required), e.g. 18cm"),
    "elements": Setting("elements", "auto", "number of rod elements N, or auto: the cascade's "
                        "converged mesh", metavar="N"),
    "criterion": Setting("str", "paper", "stress criterion of the reported peak stress: "
                         f"{criteria_help(equations=False)}", metavar="CRITERION"),
    "ends": Setting("str", "hinged", "how the ends are held: hinged (the experiments' rotary stages), clamped "
                    "(end edges held, twist gripped) or pinned (ball joints: tangent and twist free, --twist 0)",
                    metavar="KIND"),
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
    "rod-model": CASCADE_SETTINGS["rod-model"],
    "duration": replace(CASCADE_SETTINGS["duration"], help=(
        "time limit of each level's cascade, e.g. 1ms; the levels compare the cracks within the "
        f"{CASCADE_SETTINGS['cascade-window'].shown} cascade window after the first")),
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


def setting_options(spec: dict[str, Setting], names: tuple[str, ...], after: str = "config",
                    flags: dict[str, tuple[str, ...]] | None = None) -> Callable[[Callable], Callable]:
    """A decorator giving a command one typer option per setting of names (spec's, in that order,
    after its parameter `after`; flags: an option's own flags, e.g. '--free-fragments/--frozen-fragments'),
    each made by option(): the command itself takes them as **given (by Python name: end_distance),
    ready for resolve(spec, given, config). The options are named once, in the settings table."""
    import inspect

    flags = flags or {}
    kinds = {"int": Optional[int], "bool": Optional[bool]}

    def decorate(command: Callable) -> Callable:
        own = [p for p in inspect.signature(command).parameters.values() if p.kind is not p.VAR_KEYWORD]
        generated = [inspect.Parameter(name.replace("-", "_"), inspect.Parameter.KEYWORD_ONLY,
                                       default=option(spec, name, *flags.get(name, ())),
                                       annotation=kinds.get(spec[name].kind, Optional[str])) for name in names]
        at = [p.name for p in own].index(after) + 1
        params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) if p.kind is p.POSITIONAL_OR_KEYWORD and i >= at
                  else p for i, p in enumerate(own)]
        command.__signature__ = inspect.Signature(params[:at] + generated + params[at:])
        return command

    return decorate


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
    from ..model.fracture import fracture_model

    return fracture_model(settings.get("fracture-model"), crack_speed=settings.get("crack-speed"),
                          incubation_time=settings.get("incubation-time"))
