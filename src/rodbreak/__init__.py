"""rodbreak: fracture cascades in brittle elastic rods (twist- and quench-controlled fragmentation)."""

from .material import Material, ParameterError, spaghetti, preset
from .rod import Rod
from .boundary import Clamped, Hinged, Pinned, Free
from .dynamics import simulate, SimulationError, DynamicsResult, stable_time_step

__version__ = "0.1.0"

__all__ = ["Material", "ParameterError", "spaghetti", "preset", "Rod", "Clamped", "Hinged",
           "Pinned", "Free", "simulate", "SimulationError", "DynamicsResult", "stable_time_step",
           "__version__"]
