"""Analytic Hessian (hessian.py) against central finite differences of kernels.internal_forces."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import rodbreak as rb
from rodbreak.solvers.statics import hessian as hs
from rodbreak.rods.der import kernels
from rodbreak.model.boundary import assemble

from conftest import random_rod

MAT = rb.spaghetti()
TERMS = {"stretch": (1.0, 0.0, 0.0), "bend": (0.0, 1.0, 0.0), "twist": (0.0, 0.0, 1.0)}


def gradient(rod, stiffness, bc):
    """DOF gradient -(force, torque) (4M-1,) of kernels.internal_forces with the given stiffness."""
    force = np.zeros((rod.n_vertices, 3))
    torque = np.zeros(rod.n_links)
    energy = np.zeros(kernels.N_ENERGY)
    kernels.internal_forces(rod.geometry(), np.asarray(stiffness, float), kernels.boundary(bc),
                            force, torque, energy)
    out = np.empty(hs.n_dofs(rod.n_vertices))
    hs.interleave(-force, -torque, out)
    return out


def fd_jacobian(rod, stiffness, bc, columns, rel_step=1e-6, angle_step=1e-3):
    """Central differences of the gradient over the given DOF columns; frames time-parallel transported.

    The gradient is linear in the twist angles (frames do not depend on them), so angle columns
    take a large step, which keeps the roundoff of the stiff stretch forces out of them.
    """
    n = hs.n_dofs(rod.n_vertices)
    h_pos = rel_step * float(np.mean(rod.rest_lengths))
    jac = np.zeros((n, n))
    for c in columns:
        step = angle_step if c % 4 == 3 else h_pos
        sides = []
        for sign in (1.0, -1.0):
            moved = rod.copy()
            delta = np.zeros(n)
            delta[c] = sign * step
            dx = np.zeros((rod.n_vertices, 3))
            dtheta = np.zeros(rod.n_links)
            hs.deinterleave(delta, dx, dtheta)
            moved.positions += dx
            moved.twist += dtheta
            moved.update_frames()
            sides.append(gradient(moved, stiffness, bc))
        jac[:, c] = (sides[0] - sides[1]) / (2.0 * step)
    return jac


def block_errors(analytic, numeric, rows, columns):
    """Largest error relative to the largest entry, per block (positions / angles) of rows x columns."""
    out = {}
    is_angle = np.arange(analytic.shape[0]) % 4 == 3
    for name_r, mask_r in (("x", ~is_angle), ("theta", is_angle)):
        for name_c, mask_c in (("x", ~is_angle), ("theta", is_angle)):
            r = np.intersect1d(rows, np.flatnonzero(mask_r))
            c = np.intersect1d(columns, np.flatnonzero(mask_c))
            a = analytic[np.ix_(r, c)]
            scale = np.max(np.abs(a), initial=0.0)
            if scale > 0.0:
                out[name_r + name_c] = np.max(np.abs(a - numeric[np.ix_(r, c)])) / scale
    return out


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(3, 9), amplitude=st.floats(0.05, 0.8),
       twist=st.floats(0.0, 2.0))
def test_each_term_matches_finite_differences_on_random_rods(seed, n, amplitude, twist):
    rod = random_rod(MAT, n, seed, amplitude=amplitude, twist=twist)
    bc = assemble(rod, ())
    every = np.arange(hs.n_dofs(rod.n_vertices))
    for name, stiffness in TERMS.items():
        analytic = hs.band_to_dense(hs.hessian_with(rod, stiffness, bc.stage_link))
        numeric = fd_jacobian(rod, stiffness, bc, every)
        errors = block_errors(analytic, numeric, every, every)
        assert errors and max(errors.values()) < 1e-6, (name, errors)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(3, 8))
def test_full_hessian_with_material_stiffness(seed, n):
    rod = random_rod(MAT, n, seed, amplitude=0.4, twist=1.0)
    bc = assemble(rod, ())
    every = np.arange(hs.n_dofs(rod.n_vertices))
    analytic = hs.band_to_dense(hs.hessian(rod))
    numeric = fd_jacobian(rod, (MAT.stretch_stiffness, MAT.bending_stiffness, MAT.twist_stiffness),
                          bc, every)
    # entries scaled by the stiffness of their kind (positions ~ EI / h^3, angles ~ GJ / h)
    assert max(block_errors(analytic, numeric, every, every).values()) < 1e-6


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(4, 9), tw=st.floats(-6.0, 6.0))
def test_stage_terms_in_the_hinged_directions(seed, n, tw):
    # hinged ends: end vertices fixed, neighbours keep z; stage springs on both end edges
    rng = np.random.default_rng(seed)
    s = np.linspace(0, MAT.length, n + 1)
    pos = np.stack([s, 0.03 * np.sin(np.pi * s / MAT.length), np.zeros_like(s)], axis=1)
    pos[2:-2, 2] += 0.004 * rng.normal(size=n - 3)
    rod = rb.Rod.from_centerline(MAT, pos, twist=rng.normal(size=n))
    bc = assemble(rod, (rb.Hinged("start", twist_angle=0.4), rb.Hinged("end", twist_angle=tw)))
    n_dof = hs.n_dofs(rod.n_vertices)
    last = rod.n_vertices - 1
    fixed = [0, 1, 2, 6, 4 * (last - 1) + 2, 4 * last, 4 * last + 1, 4 * last + 2]
    free = np.setdiff1d(np.arange(n_dof), fixed)
    for stiffness in TERMS.values():
        analytic = hs.band_to_dense(hs.hessian_with(rod, stiffness, bc.stage_link))
        numeric = fd_jacobian(rod, stiffness, bc, free)
        errors = block_errors(analytic, numeric, np.arange(n_dof), free)
        assert max(errors.values()) < 1e-6, errors
    # the stage springs alone: theta-theta diagonal 2 GJ / lbar on the end edges
    stages_only = hs.band_to_dense(hs.hessian_with(rod, (0.0, 0.0, 1.0), bc.stage_link)) - \
        hs.band_to_dense(hs.hessian_with(rod, (0.0, 0.0, 1.0), np.zeros(0, np.int64)))
    expected = np.zeros((n_dof, n_dof))
    for j in (0, n - 1):
        expected[4 * j + 3, 4 * j + 3] = 2.0 / rod.rest_lengths[j]
    assert np.allclose(stages_only, expected, rtol=1e-12, atol=1e-9)


def test_helix_with_reference_twist():
    # a deformed helix has reference twist everywhere, so dm/de and m d^2m are exercised
    n = 14
    s = np.linspace(0, 1, n + 1)
    pos = np.stack([0.03 * np.cos(4 * s), 0.03 * np.sin(4 * s), 0.2 * s], axis=1)
    rod = rb.Rod.from_centerline(MAT, pos, twist=np.linspace(0, 3, n))
    rod.positions[:, 0] += 0.003 * np.sin(9 * s)
    rod.update_frames()
    assert np.max(np.abs(rod.reference_twist)) > 1e-3
    bc = assemble(rod, ())
    every = np.arange(hs.n_dofs(rod.n_vertices))
    analytic = hs.band_to_dense(hs.hessian_with(rod, TERMS["twist"], bc.stage_link))
    numeric = fd_jacobian(rod, TERMS["twist"], bc, every)
    assert max(block_errors(analytic, numeric, every, every).values()) < 1e-6


def test_symmetry_bend_and_stretch_always_twist_only_without_twist_strain():
    rod = random_rod(MAT, 8, 11, amplitude=0.5, twist=1.5)
    bc = assemble(rod, ())
    for name in ("stretch", "bend"):
        h = hs.band_to_dense(hs.hessian_with(rod, TERMS[name], bc.stage_link))
        assert np.max(np.abs(h - h.T)) <= 1e-12 * np.max(np.abs(h)), name
    h = hs.band_to_dense(hs.hessian_with(rod, TERMS["twist"], bc.stage_link))
    # with twist strain m != 0 the Jacobian of the first variation is not symmetric (holonomy)
    assert np.max(np.abs(h - h.T)) > 1e-3 * np.max(np.abs(h))
    # with m = 0 at every joint only the symmetric w w^T part is left
    rod.twist[:] = 0.0
    for i in range(1, rod.n_links):
        rod.twist[i] = rod.twist[i - 1] - rod.reference_twist[i]
    h = hs.band_to_dense(hs.hessian_with(rod, TERMS["twist"], bc.stage_link))
    assert np.max(np.abs(h - h.T)) <= 1e-12 * np.max(np.abs(h))


def test_band_layout_is_what_solve_banded_wants():
    from scipy.linalg import solve_banded

    rod = random_rod(MAT, 7, 5, amplitude=0.3, twist=0.5)
    band = hs.hessian(rod)
    assert band.shape == (2 * hs.BANDWIDTH + 1, 4 * rod.n_vertices - 1)
    dense = hs.band_to_dense(band) + np.eye(band.shape[1]) * 1e3  # make it regular
    shifted = band.copy()
    shifted[hs.BANDWIDTH] += 1e3
    rhs = np.random.default_rng(0).normal(size=band.shape[1])
    assert np.allclose(solve_banded((hs.BANDWIDTH, hs.BANDWIDTH), shifted, rhs),
                       np.linalg.solve(dense, rhs), rtol=1e-9, atol=1e-12)


def test_interleave_roundtrip_and_dof_count():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(6, 3))
    theta = rng.normal(size=5)
    q = np.empty(hs.n_dofs(6))
    hs.interleave(x, theta, q)
    assert q.shape == (23,) and q[4 * 2 + 1] == x[2, 1] and q[4 * 3 + 3] == theta[3]
    x2, t2 = np.empty_like(x), np.empty_like(theta)
    hs.deinterleave(q, x2, t2)
    assert np.array_equal(x, x2) and np.array_equal(theta, t2)


@pytest.mark.parametrize("term", list(TERMS))
def test_a_wrong_hessian_would_fail(term):
    # the block comparison is sensitive: a 1e-4 change of one entry of a term is detected
    rod = random_rod(MAT, 5, 3, amplitude=0.4, twist=1.0)
    bc = assemble(rod, ())
    every = np.arange(hs.n_dofs(rod.n_vertices))
    analytic = hs.band_to_dense(hs.hessian_with(rod, TERMS[term], bc.stage_link))
    numeric = fd_jacobian(rod, TERMS[term], bc, every)
    r, c = np.unravel_index(np.argmax(np.abs(analytic)), analytic.shape)
    analytic[r, c] *= 1.0 + 1e-4
    assert max(block_errors(analytic, numeric, every, every).values()) > 1e-6
