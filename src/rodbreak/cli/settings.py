"""The settings of the commands: each one's kind of quantity, default and help; TOML config files;
and their values in SI, command-line values over config values over defaults."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..material import Material, preset
from ..units import UserError, parse_setting

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib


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
    """One setting's value as the Python object the API wants (SI float, int, str, bool)."""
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
