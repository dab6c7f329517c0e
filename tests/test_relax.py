"""Dynamic relaxation (solvers.relax): a perturbed rod comes to rest at the equilibrium Newton finds."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers.relax import relax

MAT = rb.spaghetti()


def test_a_perturbed_twisted_equilibrium_relaxes_back_to_newtons():
    eq = rb.equilibrium(MAT, 0.18, np.radians(200), n_elements=20)
    rod = eq.rod.copy()
    rng = np.random.default_rng(1)
    rod.positions[2:-2] += 2e-4 * rng.standard_normal((rod.n_vertices - 4, 3))  # 0.2 mm kicks, ends held
    rod.update_frames()
    assert np.abs(rod.positions - eq.rod.positions).max() > 1e-3 * MAT.length
    out, chunks = relax(rod, eq.boundary, tol=1e-12)
    assert chunks > 10 and np.all(out.velocities == 0.0) and np.all(out.twist_rate == 0.0)
    assert np.abs(out.positions - eq.rod.positions).max() < 1e-8 * MAT.length
    m1, _ = out.material_frames()
    assert np.abs(m1 - eq.rod.material_frames()[0]).max() < 1e-7
    assert rod.positions[5, 0] != out.positions[5, 0]  # the rod given is not changed


def test_a_rod_that_cannot_settle_in_time_is_refused_naming_max_periods():
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=20)
    rod = eq.rod.copy()
    rod.positions[5, 1] += 1e-3
    rod.update_frames()
    with pytest.raises(rb.ParameterError, match="^max_periods must be more than 0.1 lowest bending periods"):
        relax(rod, eq.boundary, tol=1e-12, max_periods=0.1)


def test_moving_ends_are_held_still_while_the_rod_relaxes():
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=20)
    moving = (rb.Hinged("start", velocity=(1e-2, 0.0, 0.0)), rb.Hinged("end", velocity=(-1e-2, 0.0, 0.0),
                                                                       twist_rate=3.0))
    out, _ = relax(eq.rod, moving, tol=1e-8)
    assert np.abs(out.positions[[0, -1]] - eq.rod.positions[[0, -1]]).max() == 0.0
    assert np.abs(out.positions - eq.rod.positions).max() < 1e-6 * MAT.length
