"""The sudden release of a bent rod against the similarity solution of Audoly and Neukirch (2005)."""

import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.model import theory
from rodbreak.experiments.release import Release

MAT = rb.spaghetti()


def test_similarity_profile_solves_the_beam_equation_with_a_free_end():
    # kappa = kappa0 f(s / sqrt(c t)) must satisfy kappa_tt + c^2 kappa_ssss = 0 (finite differences
    # at a few (s, t)) and the free-end conditions kappa = kappa_s = 0
    c, h = MAT.bending_constant, 1e-4
    kappa = lambda s, t: theory.release_curvature_ratio(s / math.sqrt(c * t))  # noqa: E731
    for s, t in ((0.01, 1e-4), (0.02, 3e-4), (0.005, 2e-5)):
        dt = 1e-3 * t
        k_tt = (kappa(s, t + dt) - 2 * kappa(s, t) + kappa(s, t - dt)) / dt ** 2
        k_ssss = (kappa(s + 2 * h, t) - 4 * kappa(s + h, t) + 6 * kappa(s, t) - 4 * kappa(s - h, t)
                  + kappa(s - 2 * h, t)) / h ** 4
        assert abs(k_tt + c ** 2 * k_ssss) < 2e-3 * abs(k_tt)
    assert theory.release_curvature_ratio(0.0) == pytest.approx(0.0, abs=1e-15)
    assert (theory.release_curvature_ratio(1e-6) - theory.release_curvature_ratio(0.0)) / 1e-6 < 1e-5
    assert theory.release_curvature_ratio(400.0) == pytest.approx(1.0, abs=0.01)


def test_similarity_peak_is_1_428_at_eta_squared_4_pi():
    eta = np.linspace(0.0, 10.0, 100001)
    f = theory.release_curvature_ratio(eta)
    assert eta[np.argmax(f)] ** 2 == pytest.approx(4 * math.pi, rel=1e-4)
    assert theory.RELEASE_PEAK_RATIO == pytest.approx(1.428, abs=5e-4)


@pytest.mark.parametrize("n_elements", [200, pytest.param(400, marks=pytest.mark.slow)])
def test_released_arc_overshoots_as_the_similarity_solution(n_elements):
    r = Release(MAT, curvature=10.0, mode="end", n_elements=n_elements).run()
    assert r.overshoot == pytest.approx(theory.RELEASE_PEAK_RATIO, abs=0.03)
    # where the overshoot is: the peak position sqrt(4 pi c t) at its time, to two edges
    assert r.overshoot_distance == pytest.approx(
        float(theory.release_peak_position(MAT, r.overshoot_time)), abs=2 * MAT.length / n_elements)
