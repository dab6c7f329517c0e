"""The fracture cascade: Feynman's observation, C, the minimum fragment length, symmetry, energy."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers import cascade
from rodbreak.solvers.dynamics import elastic_state
from rodbreak.rods.der.resolution import ResolutionWarning
from rodbreak.solvers.statics import equilibrium

MAT = rb.spaghetti()
LAM = 0.036


@pytest.fixture(scope="module")
def zero_twist():
    return cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM)


def test_feynman_zero_twist_breaks_into_more_than_two(zero_twist):
    assert zero_twist.n_fragments > 2
    assert zero_twist.events[0].time == 0.0
    assert zero_twist.events[0].position == pytest.approx(MAT.length / 2)
    np.testing.assert_allclose(zero_twist.fragment_lengths.sum(), MAT.length, rtol=1e-12)


def test_supercritical_twist_breaks_in_two():
    # twisted by 300 degrees and bent until the paper's sigma_c = 19 MPa is reached
    result = cascade.predict(MAT, np.radians(300), min_fragment_length=LAM)
    assert result.n_fragments == 2
    assert result.settings["end_distance"] > 0.19  # it broke barely bent
    # the same rod replayed at the end distance where it broke
    again = cascade.replay(MAT, result.settings["end_distance"], np.radians(300),
                           min_fragment_length=LAM)
    assert again.n_fragments == 2


def test_C_is_about_1_5_and_nearly_independent_of_kappa_c():
    results = [cascade.replay(MAT, d, 0.0, min_fragment_length=LAM) for d in (0.21, 0.18, 0.15)]
    for r in results:
        assert r.C_peak == pytest.approx(1.5, abs=0.05)  # the paper's C, the instantaneous peak
        assert 1.36 < r.C < 1.41 < r.C_peak              # the README's range; averaging lowers it
    values = [r.C for r in results]
    assert max(values) - min(values) < 0.03  # kappa_c changes by 35 % over these end distances


def test_events_respect_the_minimum_fragment_length():
    for lam, disorder, seed in ((0.02, 0.0, None), (0.03, 0.03, 1), (0.05, 0.03, 2), (0.015, 0.05, 3)):
        result = cascade.replay(MAT, 0.17, 0.0, min_fragment_length=lam,
                                strength_disorder=disorder, seed=seed)
        positions = np.sort([e.position for e in result.events])
        assert np.all(result.fragment_lengths >= lam - 1e-12)
        assert np.all(np.diff(np.concatenate(([0.0], positions, [MAT.length]))) >= lam - 1e-12)
        assert all(e.stress >= e.critical_stress for e in result.events)
    # a small lambda lets the cascade go further
    many = cascade.replay(MAT, 0.17, 0.0, min_fragment_length=0.015)
    few = cascade.replay(MAT, 0.17, 0.0, min_fragment_length=0.05)
    assert many.n_fragments > few.n_fragments


def test_deterministic_for_a_seed_and_disorder_breaks_the_symmetry():
    a = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, strength_disorder=0.03, seed=7)
    b = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, strength_disorder=0.03, seed=7)
    assert [e.as_dict() for e in a.events] == [e.as_dict() for e in b.events]
    np.testing.assert_array_equal(a.positions, b.positions)
    patterns = {tuple(round(e.position, 6) for e in r.events) for r in [a] + [cascade.replay(
        MAT, 0.18, 0.0, min_fragment_length=LAM, strength_disorder=0.03, seed=s) for s in range(2)]}
    assert len(patterns) > 1
    assert any(not _mirror_symmetric(p) for p in patterns)


def _mirror_symmetric(positions, tol=1e-9):
    p = np.sort(np.asarray(positions))
    return np.allclose(p, np.sort(MAT.length - p), atol=tol)


def test_no_disorder_gives_a_mirror_symmetric_pattern(zero_twist):
    positions = [e.position for e in zero_twist.events]
    assert len(positions) >= 3
    assert _mirror_symmetric(positions)
    np.testing.assert_allclose(zero_twist.fragment_lengths, zero_twist.fragment_lengths[::-1], atol=1e-12)
    twisted = cascade.replay(MAT, 0.18, np.radians(180), min_fragment_length=LAM)
    assert _mirror_symmetric([e.position for e in twisted.events])


def test_released_energy_is_the_joint_energy_and_the_books_balance(zero_twist):
    # released energy at a crack = elastic energy before minus after the split
    eq = equilibrium(MAT, 0.18, np.radians(90))
    vertex = eq.peak_index
    before = elastic_state(eq.rod, eq.boundary)[2].sum()
    after = elastic_state(eq.rod.split_at(vertex), eq.boundary)[2].sum()
    assert cascade.joint_energy(eq.rod, vertex) == pytest.approx(before - after, rel=1e-10)
    assert before - after > 0
    result = zero_twist
    assert all(e.released_energy > 0 for e in result.events)
    # initial energy = what is left + released by cracks + damped + frozen out with fragments
    total = result.energy("total")
    books = (total + result.energy("dissipated") + result.frozen_kinetic_energy
             + np.array([sum(e.released_energy for e in result.events if e.time <= t)
                         for t in result.times]))
    later = result.times > result.events[-1].time
    assert abs(books[later][-1] - total[0]) < 2e-3 * total[0]


def test_new_ends_are_free_and_fragments_freeze():
    eq = equilibrium(MAT, 0.18, 0.0)
    broken = eq.rod.split_at(eq.peak_index)
    assert broken.n_vertices == eq.rod.n_vertices + 1
    assert len(broken.pieces()) == 2
    kappa = broken.curvature()
    assert kappa[eq.peak_index] == 0.0 and kappa[eq.peak_index + 1] == 0.0
    # the pieces no longer act on each other: moving one leaves the other's forces unchanged
    f0 = elastic_state(broken, eq.boundary)[0]
    moved = broken.copy()
    moved.positions[eq.peak_index + 1:] += np.array([1e-3, 2e-3, -1e-3])
    moved.update_frames()
    f1 = elastic_state(moved, eq.boundary)[0]
    np.testing.assert_allclose(f1[: eq.peak_index + 1], f0[: eq.peak_index + 1], atol=1e-12)
    # frozen fragments stay where they broke off; moving ones go on
    result = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, stop_when_done=False,
                            duration=1e-3)
    loose = np.nonzero(result.final.frozen_vertex)[0]
    assert loose.size > 0
    # a crack is through (the fragment comes loose) one opening time after it started
    t_free = result.times > result.events[-1].time + result.settings["opening_time_s"] + 1e-6
    drift = np.abs(result.positions[t_free][:, loose] - result.positions[t_free][-1, loose]).max()
    assert drift == 0.0
    moving = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, freeze_fragments=False,
                            stop_when_done=False, duration=1e-3)
    assert not np.any(moving.final.frozen_vertex)


def test_history_is_in_the_final_layout(zero_twist):
    r = zero_twist
    m = r.final.n_vertices
    assert r.positions.shape[1:] == (m, 3) and r.curvature.shape[1] == m and r.stress.shape[1] == m
    assert np.all(np.diff(r.times) > 0)
    # before the first crack opens, both copies of a cracked vertex sit at the same point
    gaps = np.nonzero(~r.final.link_on)[0]
    np.testing.assert_array_equal(r.positions[0, gaps], r.positions[0, gaps + 1])
    np.testing.assert_allclose(r.stress[0].max(), r.sigma_c, rtol=1e-9)


def test_bad_cascade_input_is_a_clear_error():
    eq = equilibrium(MAT, 0.2, 0.0)
    with pytest.raises(rb.ParameterError, match="min_fragment_length"):
        cascade.run_cascade(eq.rod, eq.boundary, "replay", MAT.length)
    with pytest.raises(rb.ParameterError, match="min_fragment_length"):
        cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.13)
    with pytest.raises(rb.ParameterError, match="sigma_c"):
        cascade.run_cascade(eq.rod, eq.boundary, "guess", 0.03)
    with pytest.raises(rb.ParameterError, match="sigma_c"):
        cascade.run_cascade(eq.rod, eq.boundary, -1.0, 0.03)
    with pytest.raises(rb.ParameterError, match="criterion"):
        cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.03, criterion="tresca")
    with pytest.raises(rb.ParameterError, match="strength_disorder"):
        cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.03, strength_disorder=-0.1)


def test_shape_disorder_is_relaxed_before_the_fracture_test():
    # 1 mm of smooth imperfection on the loaded rod: unrelaxed, its kinks would set sigma_c ~ 5e8 Pa
    plain = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, fracture_model="paper",
                           n_elements=50)
    moved = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, fracture_model="paper",
                           n_elements=50, shape_disorder=1e-3, seed=1)
    assert moved.sigma_c == pytest.approx(plain.sigma_c, rel=1e-9)
    assert moved.settings["shape_disorder"] == 1e-3
    assert moved.settings["shape_relaxation"] < 1e-9   # back on the same equilibrium
    assert moved.summary()["shape_relaxation_m"] == moved.settings["shape_relaxation"]
    np.testing.assert_allclose(moved.initial.positions, plain.initial.positions, atol=1e-9)


def test_shape_imperfection_is_smooth_normal_and_the_same_on_every_mesh():
    amplitude = 2e-3
    fields = {}
    for n in (50, 200):
        rod = equilibrium(MAT, 0.18, 0.3, n_elements=n).rod
        u = cascade.shape_imperfection(rod, amplitude, np.random.default_rng(5))
        edges = np.diff(rod.positions, axis=0)
        tangent = edges[:-1] / np.linalg.norm(edges[:-1], axis=1)[:, None] + \
            edges[1:] / np.linalg.norm(edges[1:], axis=1)[:, None]
        assert np.max(np.abs(np.sum(u[1:-1] * tangent, axis=1))) < 1e-12 * amplitude * n
        assert np.max(np.abs(u[[0, -1]])) < 1e-12 * amplitude   # sin(k pi s / L) = 0 at the ends
        fields[n] = u
    # the 50-element vertices are every 4th of the 200-element ones: the same field, up to the
    # O(h^2) change of the tangent the normals are built from
    np.testing.assert_allclose(fields[200][::4], fields[50], atol=2e-3 * amplitude)
    rod = equilibrium(MAT, 0.18, 0.0, n_elements=100).rod
    rng = np.random.default_rng(0)
    mean_square = np.mean([np.mean(np.sum(cascade.shape_imperfection(rod, amplitude, rng) ** 2, axis=1))
                           for _ in range(400)])
    # E|u|^2 = amplitude^2 (the sum over vertices of sin^2 is M/2 up to the ends: 1 % at M = 101)
    assert np.sqrt(mean_square) == pytest.approx(amplitude, rel=0.04)


def test_every_event_names_the_gap_link_its_crack_became():
    # the link index, not a match by arc length: each crack is one gap of the final layout, at
    # the event's position, and the gaps are exactly the events' links
    with pytest.warns(ResolutionWarning):  # 200 elements: coarse, and quick
        coarse = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=0.02, n_elements=200,
                                measure_C=False)
    for result in (cascade.replay(MAT, 0.18, 0.0, min_fragment_length=LAM, fracture_model="paper",
                                  n_elements=50, strength_disorder=0.03, seed=3, measure_C=False),
                   coarse):
        links = np.array([e.link for e in result.events])
        gaps = np.flatnonzero(~result.final.link_on)
        assert sorted(links.tolist()) == gaps.tolist()
        s = result.final.arc_length
        for e in result.events:
            assert s[e.link] == pytest.approx(e.position, abs=1e-12)
            assert s[e.link + 1] == pytest.approx(e.position, abs=1e-12)  # both sides of the crack
    assert result.C is None and result.C_peak is None  # not measured when not asked for
