"""The dynamic fracture cascade: damped Kirchhoff dynamics with the fracture rule (paper, Model).

A rod on the point of fracture breaks where its stress reaches sigma_c; bending and twist waves
run from the new free ends and further fractures follow wherever the stress reaches sigma_c,
never leaving a piece shorter than the minimum fragment length lambda. The compiled loop
(the rod model's compiled integrate) runs until a joint breaks; run.py splits the rod there, freezes fragments
that have come loose (the paper's choice, optional) and goes on.

Modules: result (FractureEvent, CascadeSettings, CascadeResult), run (run_cascade and C),
experiments (replay, predict, shape disorder).
"""

from .experiments import (SHAPE_MODES, check_run_size, imperfect_equilibrium, min_fragment_length_of,
                          predict, replay, shape_imperfection)
from .result import RESOLUTION_KEYS, CascadeResult, CascadeSettings, FractureEvent
from .run import (C_HISTORY_BYTES, binary_fracture_ratio, check_seed, joint_energy, joint_stresses,
                  release_cut, run_cascade, strength_profile, trailing_mean)

__all__ = ["SHAPE_MODES", "min_fragment_length_of", "check_run_size", "imperfect_equilibrium", "predict", "replay",
           "shape_imperfection", "RESOLUTION_KEYS", "CascadeResult", "CascadeSettings",
           "FractureEvent", "C_HISTORY_BYTES", "binary_fracture_ratio", "check_seed",
           "joint_energy", "joint_stresses", "release_cut", "run_cascade", "strength_profile", "trailing_mean"]
