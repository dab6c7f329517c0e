"""The analytic Hessian of a rod's elastic energy as a banded matrix (formulas: kernels/elastic.py).

The band layout is that of scipy.linalg.solve_banded with BANDWIDTH sub- and super-diagonals:
band[BANDWIDTH + r - c, c] = H[r, c] over the interleaved DOFs q = [x_0, y_0, z_0, theta_0, ...]
(4 M - 1 of them).
"""

from __future__ import annotations

import numpy as np

from ...rods.der.kernels import (BANDWIDTH, DOF_PER_VERTEX, assemble_hessian, deinterleave, eliminate_dofs,  # noqa: F401
                                 interleave)


def n_dofs(n_vertices: int) -> int:
    """Number of degrees of freedom 4 M - 1 of a rod with M vertices."""
    return DOF_PER_VERTEX * n_vertices - 1


def band_to_dense(band: np.ndarray) -> np.ndarray:
    """The full (N, N) matrix of a (2 BANDWIDTH + 1, N) band."""
    n = band.shape[1]
    dense = np.zeros((n, n))
    for r in range(n):
        for c in range(max(0, r - BANDWIDTH), min(n, r + BANDWIDTH + 1)):
            dense[r, c] = band[BANDWIDTH + r - c, c]
    return dense


def hessian(rod, boundary=()) -> np.ndarray:
    """Banded Hessian (2 BANDWIDTH + 1, 4M - 1) of the rod's elastic energy under the boundary's stages [SI]."""
    from ...model.boundary import assemble

    bc = assemble(rod, boundary)
    return hessian_with(rod, np.array(rod.material.stiffnesses), bc.stage_link)


def hessian_with(rod, stiffness: np.ndarray, stage_link: np.ndarray) -> np.ndarray:
    """Banded Hessian (2 BANDWIDTH + 1, 4M - 1) for explicit stiffness (EA, EI, GJ) and stage links."""
    band = np.zeros((2 * BANDWIDTH + 1, n_dofs(rod.n_vertices)))
    assemble_hessian(rod.geometry(), np.asarray(stiffness, float), np.asarray(stage_link, np.int64),
                     band)
    return band
