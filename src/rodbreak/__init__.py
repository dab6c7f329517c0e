"""rodbreak: fracture cascades in brittle elastic rods (twist- and quench-controlled fragmentation).

The path of one experiment: Material -> Rod -> statics (equilibrium at end distance D and
twist Tw) -> first fracture -> cascade (damped Kirchhoff dynamics + fracture rule) -> result
-> analysis. The names below are the public entry points; the modules hold the rest.

They are imported on first use (PEP 562, rodbreak.lazy), so that `import rodbreak` and the command
line's start do not pay for scipy, pandas, pint and numba's kernels: ``rodbreak.Rod``, ``from
rodbreak import simulate`` and ``rodbreak.solvers.statics`` (any submodule) load what they name.
"""

from typing import TYPE_CHECKING

from .lazy import lazy_exports

if TYPE_CHECKING:  # the same names, imported for type checkers and the API docs (griffe reads them)
    # ruff: noqa: F401 (re-exported through __all__, built from _ORIGINS)
    from .experiments.protocols import Quench, Release, run_point
    from .experiments.registry import Protocol, Setting, register_protocol
    from .model.boundary import Clamped, Free, Hinged, Pinned
    from .errors import ParameterError
    from .model.material import Material, preset, spaghetti
    from .rods.der.rod import Rod
    from .solvers.cascade import CascadeResult, FractureEvent, predict, replay, run_cascade
    from .solvers.dynamics import DynamicsResult, SimulationError, simulate, simulate_many, stable_time_step
    from .solvers.statics import Equilibrium, StaticsError, equilibrium, fracture_end_distance, loading_path

__version__ = "0.1.0"

#: each public name and the module that defines it
_ORIGINS = {
    **dict.fromkeys(("Material", "spaghetti", "preset"), ".model.material"),
    "ParameterError": ".errors",
    "Rod": ".rods.der.rod",
    **dict.fromkeys(("Clamped", "Hinged", "Pinned", "Free"), ".model.boundary"),
    **dict.fromkeys(("simulate", "simulate_many", "SimulationError", "DynamicsResult", "stable_time_step"),
                    ".solvers.dynamics"),
    **dict.fromkeys(("equilibrium", "loading_path", "fracture_end_distance", "StaticsError", "Equilibrium"),
                    ".solvers.statics"),
    **dict.fromkeys(("replay", "predict", "run_cascade", "CascadeResult", "FractureEvent"), ".solvers.cascade"),
    **dict.fromkeys(("Quench", "Release", "run_point"), ".experiments.protocols"),
    **dict.fromkeys(("Protocol", "Setting", "register_protocol"), ".experiments.registry"),
}

#: the packages a user reaches by name (rodbreak.io.save_trajectory, rodbreak.cascade.replay), in the layers
_SUBMODULES = {"material": ".model.material", "boundary": ".model.boundary", "criteria": ".model.criteria",
               "fracture": ".model.fracture", "strength": ".model.strength", "theory": ".model.theory",
               "units": ".model.units", "kernels": ".rods.der.kernels", "resolution": ".rods.der.resolution",
               "dynamics": ".solvers.dynamics", "statics": ".solvers.statics", "cascade": ".solvers.cascade",
               "history": ".solvers.history", "protocols": ".experiments.protocols",
               "release": ".experiments.release", "impact": ".experiments.impact",
               "convergence": ".experiments.convergence", "io": ".output.io", "plots": ".output.plots",
               "movie": ".output.movie", "sweep": ".studies.sweep", "calibrate": ".studies.calibrate",
               "analysis": ".studies.analysis", "reproduce": ".studies.reproduce"}

__all__ = [*_ORIGINS, "__version__"]

__getattr__, __dir__ = lazy_exports(__name__, _ORIGINS, _SUBMODULES)
