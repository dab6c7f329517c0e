"""rodbreak: fracture cascades in brittle elastic rods (twist- and quench-controlled fragmentation).

The path of one experiment: Material -> Rod -> statics (equilibrium at end distance D and
twist Tw) -> first fracture -> cascade (damped Kirchhoff dynamics + fracture rule) -> result
-> analysis. The names below are the public entry points; the modules hold the rest.

They are imported on first use (PEP 562, rodbreak.lazy), so that `import rodbreak` and the command
line's start do not pay for scipy, pandas, pint and numba's kernels: ``rodbreak.Rod``, ``from
rodbreak import simulate`` and ``rodbreak.statics`` (any submodule) load what they name.
"""

from typing import TYPE_CHECKING

from .lazy import lazy_exports

if TYPE_CHECKING:  # the same names, imported for type checkers and the API docs (griffe reads them)
    # ruff: noqa: F401 (re-exported through __all__, built from _ORIGINS)
    from .boundary import Clamped, Free, Hinged, Pinned
    from .cascade import CascadeResult, FractureEvent, predict, replay, run_cascade
    from .dynamics import DynamicsResult, SimulationError, simulate, simulate_many, stable_time_step
    from .experiments_registry import Protocol, Setting, register_protocol
    from .material import Material, ParameterError, preset, spaghetti
    from .protocols import Quench, Release, run_point
    from .rod import Rod
    from .statics import Equilibrium, StaticsError, equilibrium, fracture_end_distance, loading_path

__version__ = "0.1.0"

#: each public name and the module that defines it
_ORIGINS = {
    **dict.fromkeys(("Material", "ParameterError", "spaghetti", "preset"), ".material"),
    "Rod": ".rod",
    **dict.fromkeys(("Clamped", "Hinged", "Pinned", "Free"), ".boundary"),
    **dict.fromkeys(("simulate", "simulate_many", "SimulationError", "DynamicsResult", "stable_time_step"),
                    ".dynamics"),
    **dict.fromkeys(("equilibrium", "loading_path", "fracture_end_distance", "StaticsError", "Equilibrium"),
                    ".statics"),
    **dict.fromkeys(("replay", "predict", "run_cascade", "CascadeResult", "FractureEvent"), ".cascade"),
    **dict.fromkeys(("Quench", "Release", "run_point"), ".protocols"),
    **dict.fromkeys(("Protocol", "Setting", "register_protocol"), ".experiments_registry"),
}

__all__ = [*_ORIGINS, "__version__"]

__getattr__, __dir__ = lazy_exports(__name__, _ORIGINS)
