"""A small twist-protocol phase diagram on local processes (resumable), with the theory line.

    python examples/phase_diagram.py [output-folder]
"""

import sys

import numpy as np

import rodbreak as rb
from rodbreak.studies import analysis
from rodbreak.model import theory
from rodbreak.studies.sweep import grid_points, run_sweep

if __name__ == "__main__":  # worker processes import this file: keep the work under the guard
    out = sys.argv[1] if len(sys.argv) > 1 else "phase-diagram-example"
    points = grid_points(protocol=["twist"], twist=list(np.radians([0, 120, 240, 330])),
                         end_distance=[0.18, 0.21, 0.23], min_fragment_length=[0.03])
    table = run_sweep("rodbreak.experiments.protocols:run_point", points, out, workers=2)
    C = analysis.estimate_C(table)
    limit = theory.binary_curvature_limit(table["twist"], rb.spaghetti(), C.value)
    table["theory_binary"] = table["kappa_c_per_m"] < limit
    print(table[["twist", "end_distance", "kappa_c_per_m", "n_fragments", "theory_binary"]]
          .assign(twist=lambda t: np.degrees(t["twist"])).to_string(index=False))
    print(f"C = {C.value:.3f} +- {C.stderr:.3f}; binary fracture expected above "
          f"{np.degrees(theory.binary_onset_twist(rb.spaghetti(), C=C.value)):.0f} deg of twist")
