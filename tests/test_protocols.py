"""The experiments as code: twist-then-bend, quench, release, and the flat sweep entry point."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.model import theory
from rodbreak.solvers.planar_elastica import solve_end_distance
from rodbreak.experiments.protocols import LEAD_PERIODS, Quench, Release, run_point
from rodbreak.model.theory import quench_fragment_length

MAT = rb.spaghetti()


def test_twist_then_bend_predicts_feynman_and_binary_fracture():
    weak = rb.predict(MAT, 0.0, min_fragment_length=0.036)
    strong = rb.predict(MAT, np.radians(300), min_fragment_length=0.036)
    assert weak.n_fragments > 2
    assert strong.n_fragments == 2
    assert weak.settings["protocol"] == strong.settings["protocol"] == "twist"
    # predicting with sigma_c is replaying the end distance at which sigma_c is reached
    replayed = rb.replay(MAT, weak.settings["end_distance"], 0.0, min_fragment_length=0.036)
    assert replayed.n_fragments == weak.n_fragments
    np.testing.assert_allclose(replayed.sigma_c, MAT.critical_stress, rtol=1e-8)


@pytest.fixture(scope="module")
def quenches():
    # the protocol's machinery with the paper's fracture model and mesh (fast); the converged
    # quench is tested in test_fracture_model.py
    return {v: Quench(MAT, v, fracture_model="paper", n_elements=50).run() for v in (1e-3, 3e-2, 3e-1)}


def test_quench_fragment_number_follows_from_the_cascade(quenches):
    """N(v) is a prediction (lambda(v) = 3 cm (v / 3 mm/s)^(-1/4) is the input): each rod's pieces are its
    cracks plus one and tile the rod, none shorter than lambda(v) (so N <= L / lambda(v)), and N grows with v."""
    for v, r in quenches.items():
        lam = quench_fragment_length(v)
        assert r.n_fragments == len(r.events) + 1 == len(r.fragment_lengths)
        assert r.fragment_lengths.sum() == pytest.approx(MAT.length, rel=1e-12)
        assert r.fragment_lengths.min() >= lam - 1e-12  # the fracture rule holds
        assert r.n_fragments <= MAT.length / lam
    counts = [quenches[v].n_fragments for v in sorted(quenches)]
    assert all(a < b for a, b in zip(counts, counts[1:])), counts


def test_quench_speed_does_not_change_the_limit_curvature(quenches):
    """Paper Fig. 2c: inertia is negligible, so the first fracture happens where statics says, at the
    zero-twist critical curvature 2 sigma_c / (E r) of Eq. 3, and the kinetic to elastic energy density
    ratio at the switch is the paper's rho A v^2 / (2 EI kappa^2) on the elastica there (<< 1)."""
    kappa_c = 2 * MAT.critical_stress / (MAT.youngs_modulus * MAT.radius)
    rho_a, ei = MAT.density * np.pi * MAT.radius ** 2, MAT.youngs_modulus * np.pi * MAT.radius ** 4 / 4
    for v, r in quenches.items():
        assert r.kappa_c == pytest.approx(kappa_c, rel=1e-5)
        kappa_switch = solve_end_distance(r.settings["switch_end_distance"], MAT.length).kappa_max
        assert r.settings["kinetic_to_elastic"] == pytest.approx(
            rho_a * v ** 2 / (2 * ei * kappa_switch ** 2), rel=8e-4)  # README: kappa within 0.04 % at 50
        assert r.settings["kinetic_to_elastic"] < 1e-2
        assert r.settings["end_distance"] == pytest.approx(r.settings["quasi_static_end_distance"], abs=1e-5)
        assert r.events[0].time > 0.5 * LEAD_PERIODS * 2 * np.pi / MAT.bending_mode_frequency(1)  # after the lead


def test_release_at_the_curvature_maximum_is_the_cascade_building_block():
    lam = 0.036
    release = Release(MAT, 0.18, n_elements=50, dt=1e-6, fracture_model="paper",
                      sample_interval=1e-6).run()
    t_arrive = theory.bending_packet_time(MAT, lam, MAT.length / 2)
    ratio = release.max_curvature_ratio(exclusion=lam, until=t_arrive)
    # the paper's instantaneous cut at the release's mesh and step, sampled every step: the
    # release and the cascade's companion run behind C agree
    cascade_C = rb.replay(MAT, 0.18, min_fragment_length=lam, n_elements=50,
                          fracture_model="paper").C
    assert ratio == pytest.approx(cascade_C, rel=1e-6)
    # Audoly and Neukirch: curvature grows beyond its value before the release; the paper's model
    # gives the paper's C = 1.5 (to one decimal place, as the paper states it)
    assert round(ratio, 1) == 1.5
    assert release.max_curvature_ratio() > ratio  # and most near the new free end


def test_run_point_flat_settings():
    out = run_point({"protocol": "twist", "twist": 0.0, "end_distance": 0.18,
                     "min_fragment_length": 0.036, "index": 3, "fracture_model": "paper",
                     "n_elements": 50})
    # the same experiment through the API
    direct = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, fracture_model="paper", n_elements=50)
    assert out["n_fragments"] == direct.n_fragments and out["end_distance_m"] == 0.18
    assert out["fragment_lengths_m"] == [float(x) for x in direct.fragment_lengths]
    assert out["smallest_fragment_m"] == min(out["fragment_lengths_m"]) >= 0.036 - 1e-12
    assert (out["kappa_c_per_m"], out["sigma_c_pa"], out["C"]) == (direct.kappa_c, direct.sigma_c, direct.C)
    assert (out["first_fracture_s"], out["last_fracture_s"]) == (direct.events[0].time, direct.events[-1].time)
    assert out["n_elements"] == 50 and out["fracture_model"] == "paper"
    with pytest.raises(rb.ParameterError, match="unknown settings"):
        run_point({"protocol": "twist", "end_distance": 0.18, "bogus": 1})
    with pytest.raises(rb.ParameterError, match="protocol"):
        run_point({"protocol": "melt"})
