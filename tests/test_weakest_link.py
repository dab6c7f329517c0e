"""Predicting the first fracture of a rod whose joints have their own strengths (strength disorder,
Weibull strengths): it breaks where the stress first reaches a joint's own strength along the
loading path, with the strengths drawn at the sigma_c the user gave (never rescaled)."""

import json

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers import cascade, statics
from rodbreak.solvers.cascade.experiments import FRACTURE_POINT_TOLERANCE, at_fracture, weakest_link_fracture
from rodbreak.solvers.cascade.run import joint_strengths
from rodbreak.model.fracture import fracture_candidates
from rodbreak.experiments.protocols import Quench
from rodbreak.model.strength import MAX_MODULUS, MAX_STRENGTH_DISORDER, MIN_MODULUS

from test_cli import rodbreak  # noqa: F401  (test_cli's fixture: rodbreak in this process)

MAT = rb.spaghetti()
SIGMA_C, LAM, N = 19e6, 0.03, 40
#: a cheap cascade: the paper's instantaneous model on a small mesh, a short run
FAST = dict(min_fragment_length=LAM, n_elements=N, fracture_model="paper", duration=1e-4, measure_C=False)


def load_ratio(eq, strengths: np.ndarray) -> float:
    """max over the joints allowed to break (lambda = LAM) of stress / own strength."""
    ok = fracture_candidates(eq.rod, LAM)
    return float(np.max(eq.stress[ok] / strengths[ok]))


def drawn(seed: int, **disorder) -> np.ndarray:
    """The joint strengths (N + 1,) [Pa] of the mesh at scale SIGMA_C for this seed."""
    return joint_strengths(rb.Rod.straight(MAT, N), SIGMA_C, seed=seed, **disorder)


@pytest.mark.parametrize("disorder", [{"strength_disorder": 0.05}, {"weibull_modulus": 6.0}])
def test_predict_breaks_at_the_weakest_link_with_sigma_c_as_given(disorder):
    results = {seed: cascade.predict(MAT, 0.0, critical_stress=SIGMA_C, seed=seed, **disorder, **FAST)
               for seed in (1, 2, 3)}
    distances = [r.settings["end_distance"] for r in results.values()]
    assert len(set(distances)) == 3 and np.ptp(distances) > 1e-3   # D follows each rod's own strengths
    for seed, r in results.items():
        assert r.sigma_c == SIGMA_C                                  # the input, not a rescaled scale
        first = r.events[0]
        assert first.time == 0.0                                     # it is on the point of fracture
        strengths = drawn(seed, **disorder)
        vertex = int(np.argmin(np.abs(r.initial.arc_length - first.position)))
        # the joint that broke has the strength drawn for it at sigma_c (to the fracture-point tolerance)
        assert first.critical_stress == pytest.approx(strengths[vertex], rel=2 * FRACTURE_POINT_TOLERANCE)
        assert first.critical_stress < strengths[vertex]
    again = cascade.predict(MAT, 0.0, critical_stress=SIGMA_C, seed=2, **disorder, **FAST)
    assert again.settings["end_distance"] == results[2].settings["end_distance"]   # reproducible by seed


@pytest.mark.parametrize("twist_deg", [0.0, 200.0])
def test_found_distance_is_where_a_joint_first_reaches_its_own_strength(twist_deg):
    twist = np.radians(twist_deg)
    strengths, d, eq = weakest_link_fracture(MAT, SIGMA_C, twist, LAM, N, strength_disorder=0.05, seed=4)
    assert eq.end_distance == d
    assert 1.0 <= load_ratio(eq, strengths) < 1.0 + 1e-9     # at its own strength there
    ladders = statics.LoadingLadders()
    # and not before: at every larger D on the way down (the last a hair above D) every joint is below it
    for above in [*np.linspace(0.99 * MAT.length, d, 12, endpoint=False), d + 1e-5 * MAT.length]:
        eq_above = statics.loaded_equilibrium(MAT, float(above), twist, n_elements=N, ladders=ladders)
        assert load_ratio(eq_above, strengths) < 1.0, above


def test_untwisted_elastica_shortcut_agrees_with_the_loading_ladder():
    strengths = drawn(5, weibull_modulus=6.0)
    breakable = np.where(fracture_candidates(rb.Rod.straight(MAT, N), LAM), strengths, np.inf)
    d, _ = statics.fracture_end_distance(MAT, SIGMA_C, 0.0, n_elements=N, strengths=breakable)
    from rodbreak.solvers.statics import paths

    ladder = paths._ladder_fracture(MAT, paths._WeakestLink(SIGMA_C, breakable), 0.0, "paper", N,
                                    0.05 * MAT.length, statics.LoadingLadders(1))
    assert ladder.end_distance == pytest.approx(d, abs=1e-9 * MAT.length)


def test_zero_disorder_is_the_uniform_result():
    uniform = cascade.predict(MAT, 0.0, critical_stress=SIGMA_C, **FAST)
    zero = cascade.predict(MAT, 0.0, critical_stress=SIGMA_C, strength_disorder=0.0, seed=3, **FAST)
    assert zero.settings["end_distance"] == uniform.settings["end_distance"]
    assert list(zero.fragment_lengths) == list(uniform.fragment_lengths)
    # the weakest-link search with every joint at sigma_c finds the uniform fracture point
    d_uniform, _ = statics.fracture_end_distance(MAT, SIGMA_C, 0.0, n_elements=N)
    d_equal, _ = statics.fracture_end_distance(MAT, SIGMA_C, 0.0, n_elements=N, strengths=np.full(N + 1, SIGMA_C))
    assert d_equal == pytest.approx(d_uniform, abs=1e-9 * MAT.length)


def test_quench_switches_before_the_first_crack_of_the_rods_own_strengths():
    r = Quench(MAT, 0.1, n_elements=N, fracture_model="paper",
               cascade=dict(strength_disorder=0.05, seed=1, duration=1e-4, measure_C=False)).run()
    _, d, _ = weakest_link_fracture(MAT, SIGMA_C, 0.0, r.min_fragment_length, N, strength_disorder=0.05, seed=1)
    s = r.settings
    assert s["quasi_static_end_distance"] == d and s["switch_end_distance"] > d
    assert r.sigma_c == SIGMA_C and r.events[0].time > 0.0       # the dynamics start before the crack
    assert r.settings["end_distance"] == pytest.approx(d, abs=1e-5)


def test_shape_disorder_with_strength_disorder_still_breaks_at_once():
    # relaxing the shape moves the stress by ~1e-10: the first fracture must still start at t = 0
    r = cascade.predict(MAT, np.radians(200), critical_stress=SIGMA_C, strength_disorder=0.05, seed=3,
                        shape_disorder=1e-4, **FAST)
    assert r.events and r.events[0].time == 0.0 and r.sigma_c == SIGMA_C


def test_a_relaxed_shape_off_the_fracture_point_is_refused():
    strengths, _, eq = weakest_link_fracture(MAT, SIGMA_C, 0.0, LAM, N, strength_disorder=0.05, seed=1)
    with pytest.raises(rb.ParameterError, match="shape_disorder"):
        at_fracture(eq, 1.01 * strengths, LAM)       # as if the relaxed rod were 1 % less loaded
    assert np.all(at_fracture(eq, strengths, LAM) == strengths * (1.0 - FRACTURE_POINT_TOLERANCE))


def test_replay_keeps_scaling_the_strengths_to_the_measured_distance():
    r = cascade.replay(MAT, 0.18, 0.0, strength_disorder=0.05, seed=1, **FAST)
    assert r.events[0].time == 0.0 and r.sigma_c != SIGMA_C       # sigma_c: the scale that breaks it at D
    assert r.settings["mode"] == "replay" and r.settings["end_distance"] == pytest.approx(0.18)


def test_run_cascade_strengths_are_checked():
    eq = statics.equilibrium(MAT, 0.18, 0.0, n_elements=N)
    with pytest.raises(rb.ParameterError, match="strengths must be 41 critical stresses"):
        cascade.run_cascade(eq.rod, eq.boundary, SIGMA_C, LAM, strengths=np.full(N, SIGMA_C))
    with pytest.raises(rb.ParameterError, match="not with 'replay'"):
        cascade.run_cascade(eq.rod, eq.boundary, "replay", LAM, strengths=np.full(N + 1, SIGMA_C))


@pytest.mark.parametrize("option, value, allowed", [
    ("--weibull-modulus", "0.01", f"[{MIN_MODULUS:g}, {MAX_MODULUS:g}]"),
    ("--weibull-modulus", "1000", f"[{MIN_MODULUS:g}, {MAX_MODULUS:g}]"),
    ("--strength-disorder", "5", f"[0, {MAX_STRENGTH_DISORDER:g}]"),
    ("--strength-disorder", "-1", f"[0, {MAX_STRENGTH_DISORDER:g}]"),
])
def test_meaningless_strength_spreads_are_refused_before_any_work(rodbreak, monkeypatch, option, value, allowed):
    def no_statics(*args, **kwargs):
        raise AssertionError("statics ran before the options were checked")

    monkeypatch.setattr(statics, "fracture_end_distance", no_statics)
    monkeypatch.setattr(statics, "loaded_equilibrium", no_statics)
    for mode in (["--critical-stress", "19MPa"], ["--end-distance", "18cm"]):
        ran = rodbreak("run", *mode, option, value, "--elements", N, "--fracture-model", "paper")
        assert ran.returncode == 2
        assert ran.stderr.count("\n") == 1 and option in ran.stderr and allowed in ran.stderr


def test_run_json_reports_the_input_sigma_c_and_a_distance_per_seed(rodbreak):
    def run(seed: int) -> dict:
        ran = rodbreak("run", "--twist", "0deg", "--critical-stress", "19MPa", "--strength-disorder", "0.05",
                       "--seed", seed, "--elements", N, "--fracture-model", "paper", "--duration", "0.1ms",
                       "--json")
        assert ran.returncode == 0, ran.stderr
        return json.loads(ran.stdout)

    one, two = run(1), run(2)
    assert one["sigma_c_pa"] == two["sigma_c_pa"] == SIGMA_C
    assert one["end_distance_m"] != two["end_distance_m"]
    assert abs(one["end_distance_m"] - two["end_distance_m"]) > 1e-3
