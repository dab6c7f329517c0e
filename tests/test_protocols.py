"""The experiments as code: twist-then-bend, quench, release, and the flat sweep entry point."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak import theory
from rodbreak.protocols import Quench, Release, TwistThenBend, run_point
from rodbreak.theory import quench_fragment_length

MAT = rb.spaghetti()


def test_twist_then_bend_predicts_feynman_and_binary_fracture():
    weak = TwistThenBend(MAT, twist=0.0, min_fragment_length=0.036).run()
    strong = TwistThenBend(MAT, twist=np.radians(300), min_fragment_length=0.036).run()
    assert weak.n_fragments > 2
    assert strong.n_fragments == 2
    # predicting with sigma_c is replaying the end distance at which sigma_c is reached
    replayed = TwistThenBend(MAT, twist=0.0, end_distance=weak.settings["end_distance"],
                             min_fragment_length=0.036).run()
    assert replayed.n_fragments == weak.n_fragments
    np.testing.assert_allclose(replayed.sigma_c, MAT.critical_stress, rtol=1e-8)
    with pytest.raises(rb.ParameterError, match="not both"):
        TwistThenBend(MAT, end_distance=0.2, critical_stress=2e7).run()


@pytest.fixture(scope="module")
def quenches():
    # the protocol's machinery with the paper's fracture model and mesh (fast); the converged
    # quench is tested in test_fracture_model.py
    return {v: Quench(MAT, v, fracture_model="paper", n_elements=50).run() for v in (1e-3, 3e-2, 3e-1)}


def test_quench_fragment_number_grows_with_speed(quenches):
    counts = [quenches[v].n_fragments for v in sorted(quenches)]
    assert counts == sorted(counts) and counts[-1] > counts[0]
    for v, r in quenches.items():
        assert np.all(r.fragment_lengths >= quench_fragment_length(v) - 1e-12)


def test_quench_speed_does_not_change_the_limit_curvature(quenches):
    # paper Fig. 2c: kinetic energy is negligible, the first fracture happens where statics says
    for v, r in quenches.items():
        assert r.settings["kinetic_to_elastic"] < 1e-2
        assert r.kappa_c == pytest.approx(quenches[1e-3].kappa_c, rel=1e-3)
        assert r.settings["end_distance"] == pytest.approx(r.settings["quasi_static_end_distance"], abs=1e-5)
        assert r.events[0].time > 0.5 * 2 * np.pi / MAT.bending_mode_frequency(1)


def test_release_at_the_curvature_maximum_is_the_cascade_building_block():
    lam = 0.036
    release = Release(MAT, 0.18, n_elements=50, dt=1e-6).run()
    t_arrive = theory.bending_packet_time(MAT, lam, MAT.length / 2)
    ratio = release.max_curvature_ratio(exclusion=lam, until=t_arrive)
    # the paper's instantaneous cut at the release's mesh and step: simulate() and the cascade agree
    cascade_C = TwistThenBend(MAT, end_distance=0.18, min_fragment_length=lam, n_elements=50,
                              fracture_model="paper").run().C
    assert ratio == pytest.approx(cascade_C, rel=1e-6)
    # Audoly and Neukirch: curvature grows beyond its value before the release
    assert ratio > 1.3
    assert release.max_curvature_ratio() > ratio  # and most near the new free end


def test_run_point_flat_settings():
    out = run_point({"protocol": "twist", "twist": 0.0, "end_distance": 0.18,
                     "min_fragment_length": 0.036, "index": 3, "fracture_model": "paper",
                     "n_elements": 50})
    # the same experiment through the API
    direct = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, fracture_model="paper", n_elements=50)
    assert out["n_fragments"] == direct.n_fragments and out["end_distance_m"] == 0.18
    assert out["n_elements"] == 50 and out["fracture_model"] == "paper"
    assert out["smallest_fragment_m"] >= 0.036 - 1e-12
    with pytest.raises(rb.ParameterError, match="unknown settings"):
        run_point({"protocol": "twist", "end_distance": 0.18, "bogus": 1})
    with pytest.raises(rb.ParameterError, match="protocol"):
        run_point({"protocol": "melt"})
