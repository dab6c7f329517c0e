"""Discrete elastic rod energies: gradients against finite differences, rigid-motion invariance."""

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

import rodbreak as rb
from rodbreak.solvers.dynamics import elastic_state

from conftest import random_rod

MAT = rb.spaghetti()


def energy_after(rod, boundary, dx=None, dtheta=None):
    """Total elastic energy after moving vertices by dx and twist by dtheta, frames time-parallel transported."""
    moved = rod.copy()
    if dx is not None:
        moved.positions += dx
    if dtheta is not None:
        moved.twist += dtheta
    moved.update_frames()
    return elastic_state(moved, boundary)[2].sum()


def fd_check(rod, boundary, movable, rng, n_dirs=6, h=1e-7):
    """Directional derivatives of the energy versus -(force . dx + torque . dtheta)."""
    force, torque, _ = elastic_state(rod, boundary)
    scale = np.max(np.abs(force)) + np.max(np.abs(torque)) / MAT.length
    for _ in range(n_dirs):
        dx = rng.normal(size=rod.positions.shape) * movable * MAT.length / rod.n_links
        dtheta = rng.normal(size=rod.n_links)
        fd = (energy_after(rod, boundary, h * dx, h * dtheta)
              - energy_after(rod, boundary, -h * dx, -h * dtheta)) / (2 * h)
        analytic = -(np.sum(force * dx) + np.sum(torque * dtheta))
        ref = scale * MAT.length / rod.n_links * np.sqrt(rod.n_vertices) + abs(analytic)
        assert abs(fd - analytic) <= 2e-6 * ref, (fd, analytic)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(3, 12), amplitude=st.floats(0.05, 0.8))
def test_gradient_matches_finite_differences(seed, n, amplitude):
    rod = random_rod(MAT, n, seed, amplitude=amplitude, twist=1.0)
    rng = np.random.default_rng(seed + 1)
    fd_check(rod, (), np.ones((rod.n_vertices, 1)), rng)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(4, 10), tw=st.floats(-6.0, 6.0))
def test_gradient_with_rotary_stages_in_allowed_directions(seed, n, tw):
    # hinged ends: end vertices fixed, neighbours move in the bending plane; stage term included
    rng = np.random.default_rng(seed)
    s = np.linspace(0, MAT.length, n + 1)
    pos = np.stack([s, 0.02 * np.sin(np.pi * s / MAT.length), np.zeros_like(s)], axis=1)
    pos[2:-2, 2] += 0.005 * rng.normal(size=n - 3)
    rod = rb.Rod.from_centerline(MAT, pos, twist=rng.normal(size=n))
    boundary = (rb.Hinged("start", twist_angle=0.3), rb.Hinged("end", twist_angle=tw))
    movable = np.ones((rod.n_vertices, 3))
    movable[0] = movable[-1] = 0.0
    movable[1, 2] = movable[-2, 2] = 0.0
    fd_check(rod, boundary, movable, rng)
    # and with the end edges tilted out of the plane, in every direction
    rod.positions[1, 2] += 0.002
    rod.positions[-2, 2] -= 0.001
    rod.update_frames()
    fd_check(rod, boundary, np.ones((rod.n_vertices, 3)), rng)


def test_reference_twist_gradient_sign_on_a_helix():
    # a helix has non-zero reference twist everywhere; the gradient test must see it
    n = 20
    s = np.linspace(0, 1, n + 1)
    pos = np.stack([0.03 * np.cos(4 * s), 0.03 * np.sin(4 * s), 0.2 * s], axis=1)
    rod = rb.Rod.from_centerline(MAT, pos, twist=np.linspace(0, 2, n))
    rod.positions[:, 0] += 0.003 * np.sin(9 * s)  # transport the frames through a deformation
    rod.update_frames()
    assert np.max(np.abs(rod.reference_twist)) > 1e-3
    fd_check(rod, (), np.ones((rod.n_vertices, 1)), np.random.default_rng(3))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(3, 15))
def test_energy_invariant_under_rigid_motions(seed, n):
    rod = random_rod(MAT, n, seed, twist=1.0)
    e0 = elastic_state(rod, ())[2]
    rot = Rotation.random(random_state=seed).as_matrix()
    moved = rod.copy()
    moved.positions = rod.positions @ rot.T + np.array([0.1, -2.0, 3.0])
    moved.d1 = rod.d1 @ rot.T
    moved.tangents = rod.tangents @ rot.T
    moved.update_frames()
    e1 = elastic_state(moved, ())[2]
    np.testing.assert_allclose(e1, e0, rtol=1e-9, atol=1e-18)
    # a uniform rotation of all material frames (theta + c) costs nothing either
    spun = rod.copy()
    spun.twist = rod.twist + 0.7
    np.testing.assert_allclose(elastic_state(spun, ())[2], e0, rtol=1e-12, atol=1e-18)


def test_energies_of_known_shapes():
    # a circular arc of curvature k: bending energy 1/2 EI k^2 (arc length between the first and
    # last joint's Voronoi cells), uniform twist density w: twist energy 1/2 GJ w^2 L_interior
    n = 40
    k = 8.0
    s = np.linspace(0, MAT.length, n + 1)
    h = MAT.length / n
    # chord length that keeps edges at rest length on a circle of radius 1/k
    phi = 2 * np.arcsin(h * k / 2) * np.arange(n + 1)
    pos = np.stack([np.sin(phi) / k, (1 - np.cos(phi)) / k, np.zeros_like(phi)], axis=1)
    w = 3.0
    rod = rb.Rod.from_centerline(MAT, pos, twist=w * (s[:-1] + h / 2))
    stretch, bend, twist = elastic_state(rod, ())[2]
    assert stretch < 1e-12 * bend
    turning = 2 * np.arcsin(h * k / 2)
    kb = 2 * np.tan(turning / 2)
    np.testing.assert_allclose(bend, (n - 1) * MAT.bending_stiffness * kb**2 / (2 * h), rtol=1e-10)
    # planar arc: reference twist zero, twist energy from theta differences alone
    np.testing.assert_allclose(twist, 0.5 * MAT.twist_stiffness * w**2 * (n - 1) * h, rtol=1e-10)
    np.testing.assert_allclose(rod.curvature()[1:-1], 2 * kb / (2 * h), rtol=1e-12)
