"""The registries of the experiments: every setting once (its kind, unit, default, help and allowed
range), read by the command line's options, TOML configs and sweep points alike; and every protocol
as a class (twist, quench, impact, release), looked up by name wherever a protocol is dispatched
(protocols.point_spec and run_point, the sweep configs, the commands).

A protocol is a subclass of Protocol that declares its own settings (`settings`, by the name a sweep
point or TOML file gives them) and turns a point's flat settings into its run (parse), runs it (run,
plan), and reports it (summary, figure). `register_protocol` (also a decorator) adds one; the
built-in ones are registered on first look-up (protocols, release and impact define them).
Adding a protocol is one new module: docs/adding_a_protocol.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from ..errors import ParameterError
from ..model.criteria import criteria_help

if TYPE_CHECKING:  # pragma: no cover
    from .protocols import PointSpec
    from ..solvers.resources import RunPlan
    from ..solvers.statics import LoadingLadders


#: the cascade of every protocol is what breaks within this time after the first crack [s], and the
#: default duration of a cascade (the one place of the 2 ms; resources.CASCADE_WINDOW is this one)
CASCADE_WINDOW = 2e-3


@dataclass(frozen=True)
class Setting:
    """One setting: its kind of quantity (units.DIMENSIONS, or 'int', 'str', 'bool', 'elements'),
    default (SI), help (meaning, unit, an example), its default as --help shows it (shown; else the
    default itself), its placeholder there (metavar; else the kind's), whether it is a list (listed:
    the flag takes a comma list, a config file a TOML array as well), the allowed range [low, high]
    (None: unbounded; checked by check_setting), and the command-line option where its name with
    dashes is not it (option, without the dashes: n_elements is --elements)."""

    kind: str
    default: object = None
    help: str = ""
    shown: str = ""
    metavar: str = ""
    listed: bool = False
    low: float | None = None
    high: float | None = None
    option: str = ""

    @property
    def unit(self) -> str:
        """The SI unit of the setting's values ('' for plain kinds and ratios)."""
        from ..model.units import DIMENSIONS

        return DIMENSIONS[self.kind][0] if self.kind in DIMENSIONS else ""


def time_text(seconds: float) -> str:
    """A time [s] as --help shows a default: '2 ms', '10 us', '1 s'."""
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")):
        if seconds >= scale:
            return f"{seconds / scale:g} {unit}"
    return f"{seconds:g} s"


#: every setting a sweep point, a TOML config or a command option may give, by its Python name
#: (snake_case; the option is the name with dashes unless Setting.option says otherwise)
SETTINGS: dict[str, Setting] = {}
#: the settings a sweep point (protocols.run_point) may carry and the kind of each: the protocol, the
#: generic settings and every registered protocol's own (kept up to date by declare_setting)
POINT_KINDS: dict[str, str] = {"protocol": "str"}
#: the groups of generic settings (material, cascade, model, experiment) and their names, in order
GROUPS: dict[str, tuple[str, ...]] = {}


def declare_setting(name: str, setting: Setting, group: str | None = None, point: bool = True) -> Setting:
    """Add a setting to SETTINGS (and to POINT_KINDS unless point is False: a command's setting that
    no sweep point carries); a name declared again must have the same kind (two protocols sharing
    a setting, e.g. speed), else ValueError. Returns the setting as registered."""
    known = SETTINGS.get(name)
    if known is not None and known.kind != setting.kind:
        raise ValueError(f"setting {name!r} is already declared as a {known.kind}, not a {setting.kind}")
    SETTINGS.setdefault(name, setting)
    if point:
        POINT_KINDS.setdefault(name, setting.kind)
    if group is not None and name not in GROUPS.get(group, ()):
        GROUPS[group] = GROUPS.get(group, ()) + (name,)
    return SETTINGS[name]


def setting(name: str) -> Setting:
    """The registered setting of that name (KeyError naming the valid ones)."""
    _builtins()
    if name not in SETTINGS:
        raise KeyError(f"unknown setting {name!r}; valid: {', '.join(SETTINGS)}")
    return SETTINGS[name]


def default(name: str) -> Any:
    """The default of a setting (SI)."""
    return setting(name).default


def check_setting(name: str, value: Any) -> Any:
    """value, or ParameterError naming the setting unless it lies in the setting's [low, high]."""
    spec = setting(name)
    if spec.low is None and spec.high is None or value is None:
        return value
    low = -math.inf if spec.low is None else spec.low
    high = math.inf if spec.high is None else spec.high
    if not low <= float(value) <= high:
        unit = f" {spec.unit}" if spec.unit else ""
        raise ParameterError(f"{name} must be in [{low:g}, {high:g}]{unit}, got {value!r}")
    return value


def group(name: str) -> tuple[str, ...]:
    """The names of a group of generic settings (material, cascade, model, experiment)."""
    _builtins()
    return GROUPS[name]


def point_kinds() -> dict[str, str]:
    """The kind of each setting a sweep point may carry (the built-in protocols registered first)."""
    _builtins()
    return POINT_KINDS


# --- the generic settings (every protocol's), declared once ------------------------------------

def _declare_generic() -> None:
    """The material's constants, run_cascade's options, the fracture model's and the experiment's
    generic settings: those the commands read at start-up, before any protocol's module is imported
    (end_distance of the twist protocol, the release and `rodbreak shape` among them); the 2 ms
    cascade window and duration are CASCADE_WINDOW."""
    for name, spec in {
        "material": Setting("str", "spaghetti", "material preset (the constants below override its values)",
                            metavar="NAME"),
        "length": Setting("length", None, "rod length L, e.g. 24cm"),
        "radius": Setting("length", None, "rod radius r, e.g. 0.7mm"),
        "density": Setting("density", None, "density rho, e.g. 1.5g/cm^3"),
        "youngs_modulus": Setting("stress", None, "Young's modulus E, e.g. 3.8GPa", metavar="MODULUS"),
        "poisson_ratio": Setting("dimensionless", None, "Poisson's ratio nu in (-1, 0.5], e.g. 0.3"),
        "twist_damping": Setting("rate", None, "twist damping b of Eq. 1b, e.g. '1.68e4 1/s'"),
        "critical_stress": Setting("stress", None, "critical stress sigma_c, e.g. 19MPa"),
        "min_fragment_length": Setting("length", None, "minimum fragment length lambda: no crack leaves a "
                                       "shorter piece, e.g. 3cm"),
    }.items():
        declare_setting(name, spec, "material")
    for name, spec in {
        "duration": Setting("time", CASCADE_WINDOW, "time limit of the cascade, e.g. 1ms; beyond --cascade-window "
                            "the run goes on and reports the cracks after the window apart (late_fractures)",
                            time_text(CASCADE_WINDOW)),
        "cascade_window": Setting("time", CASCADE_WINDOW, "the cascade: what breaks within this time after the "
                                  "first crack (its fragments and events; later cracks are late_fractures), e.g. "
                                  "1ms", time_text(CASCADE_WINDOW)),
        "dt": Setting("time", None, "time step, e.g. 50ns", "auto: 0.8 of the stability limit, at most 1 us"),
        "strength_disorder": Setting("dimensionless", 0.0, "relative spread of sigma_c along the rod, "
                                     "0 to 0.3, e.g. 2percent or 0.02", "0"),
        "weibull_modulus": Setting("dimensionless", None, "Weibull modulus m of the joint strengths, instead "
                                   "of --strength-disorder: the weakest joint of the rod has scale sigma_c, a "
                                   "segment of length l scale sigma_c (l / L)^(-1/m), 1 to 200, e.g. 6",
                                   "none: no Weibull strength", "MODULUS"),
        "shape_disorder": Setting("length", 0.0, "RMS amplitude of a smooth shape imperfection, relaxed to "
                                  "equilibrium before the fracture test, e.g. 0.1mm", "0 m"),
        "freeze_fragments": Setting("bool", True, "freeze broken-off fragments where they broke off (false: "
                                    "let them move)"),
        "rod_model": Setting("str", "kirchhoff", "rod model: kirchhoff (the paper's discrete elastic rod: "
                             "unshearable, no rotary inertia of bending) or cosserat (shear, extension and "
                             "rotary inertia: a Timoshenko rod), each at its own converged mesh and stable step",
                             metavar="MODEL"),
    }.items():
        declare_setting(name, spec, "cascade")
    declare_setting("sample_interval", Setting("time", 1e-5, "time between two samples of the history, e.g. 50us",
                                               time_text(1e-5)), "cascade", point=False)
    declare_setting("free_fragments", Setting("bool", False, "let broken-off fragments move (--free-fragments) or "
                                              "freeze them where they broke off (--frozen-fragments)",
                                              "frozen-fragments"), "cascade", point=False)
    for name, spec in {
        "fracture_model": Setting("str", "dynamic", "dynamic (a crack starts after an incubation time and "
                                  "cuts the section at a finite speed; converges with the mesh) or paper "
                                  "(instantaneous, at the paper's 50 elements)", metavar="MODEL"),
        "crack_speed": Setting("speed", None, "dynamic model: speed at which a crack cuts the section, "
                               "e.g. 450m/s", "half the Rayleigh wave speed"),
        "incubation_time": Setting("time", None, "dynamic model: incubation time, over which the stress is "
                                   "averaged before a crack starts, e.g. 10us", "10 us"),
    }.items():
        declare_setting(name, spec, "model")
    for name, spec in {
        "seed": Setting("int", None, "random seed of the strength and shape disorder, an integer >= 0",
                        "a fresh random draw", "SEED"),
        "n_elements": Setting("elements", "auto", "number of rod elements N, or auto: the smallest mesh the "
                              "cascade is converged on (the paper model: 50)", metavar="N", option="elements"),
        "criterion": Setting("str", "paper", f"stress criterion: {criteria_help()}", metavar="CRITERION"),
        "twist": Setting("angle", 0.0, "total twist Tw imposed by the rotary stages, e.g. 270deg or 0.75turn",
                         "0 deg"),
        "end_distance": Setting("length", None, "replay: the end-to-end distance D at which the rod broke, "
                                "e.g. 18cm", "none: predict with --critical-stress"),
        "sigma_c": Setting("stress", None, "the critical stress of the experiment's fracture (the same setting "
                           "as critical_stress; give one)"),
    }.items():
        declare_setting(name, spec, "experiment")


_declare_generic()


# --- the protocols ------------------------------------------------------------------------------

class Protocol:
    """A protocol of experiments: subclasses set name (how a point, a config or a command names it),
    settings (its own, by point name; the generic ones are declared once here), own_min_fragment_length
    (True: a point's min_fragment_length is the protocol's own setting, not the material's constant),
    required (the settings every point of it must carry, e.g. a speed: a sweep checks a distribution's
    range with them) and sweepable (False: not a sweep point's protocol), and define parse, run, plan
    and summary (figure where the protocol has one of its own)."""

    name: ClassVar[str] = ""
    settings: ClassVar[dict[str, Setting]] = {}
    own_min_fragment_length: ClassVar[bool] = False
    required: ClassVar[tuple[str, ...]] = ()
    sweepable: ClassVar[bool] = True

    @classmethod
    def parse(cls, params: dict, context: "PointContext") -> tuple[dict, float, float | None]:
        """(the protocol's keyword settings, lambda [m], sigma_c [Pa] to check the twist against, or
        None) from the point's remaining params (the protocol's own settings taken out of it);
        ParameterError naming the first bad or missing setting."""
        raise NotImplementedError

    @classmethod
    def run(cls, spec: "PointSpec", ladders: "LoadingLadders | None" = None):
        """The point's experiment (a CascadeResult for a sweepable protocol)."""
        raise NotImplementedError

    @classmethod
    def plan(cls, spec: "PointSpec") -> "RunPlan":
        """What the point's run will take (resources.RunPlan), from its settings alone."""
        raise NotImplementedError

    @classmethod
    def summary(cls, result) -> dict:
        """The flat, JSON-able results of a run (run_point's return value)."""
        from .protocols import cascade_point_summary

        return cascade_point_summary(result)

    @classmethod
    def figure(cls, result):
        """A matplotlib figure of a run (default: the cascade's history)."""
        from ..output.plots import plot_cascade_history

        return plot_cascade_history(result)


@dataclass(frozen=True)
class PointContext:
    """What a protocol's parse gets besides its own params: the material, the twist [rad], the
    cascade options (checked), and the point's min_fragment_length [m] where the protocol owns it
    (own_min_fragment_length; None where not given)."""

    material: Any
    twist: float
    cascade: dict
    min_fragment_length: float | None = None


#: the registered protocols by name, in the order registered
PROTOCOL_CLASSES: dict[str, type[Protocol]] = {}


def register_protocol(cls: type[Protocol]) -> type[Protocol]:
    """Register a Protocol subclass under cls.name (also a class decorator), after the built-in ones:
    its settings are added to the settings registry (declare_setting; a sweep point's settings where
    cls.sweepable), and every place that dispatches a protocol by name finds it. A name registered
    again is replaced (a module reloaded). Returns cls."""
    if not (isinstance(cls, type) and issubclass(cls, Protocol)) or not cls.name:
        raise TypeError(f"a protocol must be a Protocol subclass with a name, got {cls!r}")
    _builtins()
    for name, spec in cls.settings.items():
        declare_setting(name, spec, point=cls.sweepable)
    PROTOCOL_CLASSES[cls.name] = cls
    return cls


def unregister_protocol(name: str) -> None:
    """Remove a registered protocol and the settings that only it declared (a test's protocol)."""
    cls = PROTOCOL_CLASSES.pop(name)
    shared = {key for other in PROTOCOL_CLASSES.values() for key in other.settings}
    generic = {key for names in GROUPS.values() for key in names}
    for key in set(cls.settings) - shared - generic:
        SETTINGS.pop(key, None)
        POINT_KINDS.pop(key, None)


#: the entry-point group of installed packages' protocols: each entry names a module (or its class)
#: that registers a protocol on import, loaded with the built-in ones (so sweep workers find it too)
ENTRY_POINTS = "rodbreak.experiments.protocols"
_PLUGINS_LOADED: list[bool] = []


def _builtins() -> None:
    """Register the built-in protocols first (importing rodbreak.experiments.protocols registers them, in order),
    then those of installed packages (ENTRY_POINTS), once."""
    if "twist" not in PROTOCOL_CLASSES:
        from . import protocols  # noqa: F401  (a partly imported one: it is registering them now)
    if not _PLUGINS_LOADED and "twist" in PROTOCOL_CLASSES:
        _PLUGINS_LOADED.append(True)
        from importlib.metadata import entry_points

        for entry in entry_points(group=ENTRY_POINTS):
            loaded = entry.load()  # a module registers its protocol as it is imported; a class is registered here
            if isinstance(loaded, type) and issubclass(loaded, Protocol) and loaded.name not in PROTOCOL_CLASSES:
                register_protocol(loaded)


def protocol_names(sweepable: bool = True) -> tuple[str, ...]:
    """The names of the registered protocols (only those a sweep point may run, by default)."""
    _builtins()
    return tuple(name for name, cls in PROTOCOL_CLASSES.items() if cls.sweepable or not sweepable)


def protocol_class(name: Any, sweepable: bool = True) -> type[Protocol]:
    """The registered protocol of that name; ParameterError listing the valid ones otherwise."""
    names = protocol_names(sweepable)
    if not isinstance(name, str) or name not in names:
        raise ParameterError(f"protocol must be one of {', '.join(map(repr, names))}, got {name!r}")
    return PROTOCOL_CLASSES[name]


__all__ = ["CASCADE_WINDOW", "Setting", "SETTINGS", "POINT_KINDS", "declare_setting", "setting", "default",
           "check_setting", "group", "point_kinds", "Protocol", "PointContext", "PROTOCOL_CLASSES", "register_protocol",
           "unregister_protocol", "protocol_names", "protocol_class", "time_text"]
