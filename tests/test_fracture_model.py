"""The fracture models: the dynamic model converges with the mesh, the paper model reproduces the paper's mesh.

Slow tests (--runslow) run the refinement ladders the README's convergence table comes from.
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import rodbreak as rb
from rodbreak.solvers import cascade
from rodbreak.rods.der import kernels
from rodbreak.experiments.convergence import compare_levels, converge, converge_cascade, level_row
from rodbreak.model.fracture import FractureModel, fracture_candidates, fracture_model
from rodbreak.rods import rod_model
from rodbreak.rods.der.resolution import (ResolutionWarning, auto_elements, auto_time_step,
                                          filter_wavelength, resolve, stability_limit)
from rodbreak.solvers.statics import equilibrium

from conftest import random_rod

MAT = rb.spaghetti()
DEG = np.pi / 180
pytestmark = pytest.mark.filterwarnings("ignore::rodbreak.rods.der.resolution.ResolutionWarning")


# --- the cohesive moments of an opening crack --------------------------------------------

def _energy_and_forces(rod, coh_int, coh_real, time, tau):
    """Elastic energy [J] with the opening joints' cohesive terms, forces (M, 3) and torques."""
    force = np.zeros((rod.n_vertices, 3))
    torque = np.zeros(rod.n_links)
    energy = np.zeros(kernels.N_ENERGY)
    stiffness = np.array(MAT.stiffnesses)
    no_stages = kernels.stages_only(np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    kernels.internal_forces(rod.geometry(), stiffness, no_stages, force, torque, energy)
    cracks = kernels.openings(coh_int, coh_real, np.zeros((coh_int.shape[0], 3)), tau)
    kernels.cohesive_forces(cracks, time, rod.geometry(), stiffness, force, torque, energy, False)
    return energy[2:5].sum(), force, torque


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(4, 10), phase=st.floats(0.0, 1.2))
def test_cohesive_forces_are_the_gradient_of_the_cohesive_energy(seed, n, phase):
    # the opening joint's energy g(t) (m0 . kb + T0 m - E0) must have exactly its forces
    rod = random_rod(MAT, n, seed, amplitude=0.4, twist=1.0)
    rng = np.random.default_rng(seed)
    joint = int(rng.integers(1, n))
    real = np.zeros((1, kernels.N_COH_REAL))
    real[0, :3] = rng.normal(size=3) * 1e-3
    real[0, kernels.COH_T0] = rng.normal() * 1e-3
    real[0, kernels.COH_EB0] = 2e-4
    real[0, kernels.COH_ET0] = 1e-4
    coh = np.array([[joint, 10**9]], dtype=np.int64)
    tau = 3e-6
    time = phase * tau
    _, force, torque = _energy_and_forces(rod, coh, real, time, tau)
    scale = np.abs(force).max() * MAT.length / n + np.abs(torque).max()
    h = 1e-7
    for _ in range(4):
        dx = rng.normal(size=rod.positions.shape) * MAT.length / n
        dtheta = rng.normal(size=rod.n_links)
        values = []
        for sign in (1, -1):
            moved = rod.copy()
            moved.positions += sign * h * dx
            moved.twist += sign * h * dtheta
            moved.update_frames()
            values.append(_energy_and_forces(moved, coh, real, time, tau)[0])
        fd = (values[0] - values[1]) / (2 * h)
        analytic = -(np.sum(force * dx) + np.sum(torque * dtheta))
        assert abs(fd - analytic) <= 2e-6 * (scale * np.sqrt(n) + abs(analytic))


def test_release_scale_falls_smoothly_from_one_to_zero():
    tau = 3e-6
    t = np.linspace(-1e-6, 4e-6, 501)
    g = np.array([kernels.release_scale(x, 0.0, tau) for x in t])
    assert g[t <= 0].min() == 1.0 and g[t >= tau].max() == 0.0
    assert np.all(np.diff(g) <= 0)
    assert kernels.release_scale(tau / 2, 0.0, tau) == pytest.approx(0.5, abs=1e-15)
    np.testing.assert_allclose(g, np.clip(0.5 * (1 + np.cos(np.pi * np.clip(t / tau, 0, 1))), 0, 1),
                               atol=1e-15)


def test_crack_releases_its_moment_over_the_opening_time_and_the_books_balance():
    # dynamic model: the joint's energy leaves through the crack over tau_o, not in one step
    result = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, n_elements=200,
                            sample_interval=None, duration=2e-4)
    tau = result.settings["opening_time_s"]
    dt = result.settings["dt_s"]
    assert tau == pytest.approx(2 * MAT.radius / (0.5 * MAT.rayleigh_wave_speed))
    first = result.events[0]
    gap = np.nonzero(~result.final.link_on)[0]
    crack = gap[np.argmin(np.abs(result.arc_length[gap] - first.position))]
    # both sides of the first crack move together until it is through
    during = result.times < tau - 1.5 * dt
    after = result.times > tau + 5e-6
    sep = np.linalg.norm(result.positions[:, crack] - result.positions[:, crack + 1], axis=1)
    assert sep[during].max() == 0.0 and sep[after].max() > 0.0
    # energy books: initial = left + released into cracks + damped (+ frozen)
    total = result.energy("total")
    released = np.array([sum(e.released_energy for e in result.events if e.time + tau <= t)
                         for t in result.times])
    books = total + result.energy("dissipated") + result.frozen_kinetic_energy + released
    settled = result.times > result.events[-1].time + tau
    assert abs(books[settled][-1] - total[0]) < 2e-3 * total[0]
    # the first crack released about the joint's bending energy at the start
    eq = equilibrium(MAT, 0.18, 0.0, n_elements=200)
    joint = cascade.joint_energy(eq.rod, eq.peak_index)
    assert 0.5 * joint < first.released_energy < 5 * joint


# --- the incubation-time criterion --------------------------------------------------------

def test_incubation_time_leaves_the_quasi_static_first_fracture_unchanged():
    # under slow loading the stress average is the stress: kappa_c and D are those of Eq. 3
    for twist in (0.0, 250 * DEG):
        dyn = cascade.predict(MAT, twist, min_fragment_length=0.03, n_elements=100, duration=1e-5)
        paper = cascade.predict(MAT, twist, min_fragment_length=0.03, n_elements=100, duration=1e-5,
                                fracture_model="paper")
        assert dyn.events[0].time == 0.0
        assert dyn.kappa_c == pytest.approx(paper.kappa_c, rel=1e-12)
        assert dyn.settings["end_distance"] == pytest.approx(paper.settings["end_distance"], rel=1e-12)


def test_a_pulse_shorter_than_the_incubation_time_does_not_break():
    # one joint above sigma_c for 4 us: the paper's rule breaks it, a 10 us incubation does not
    ring_n = 40
    candidate = np.zeros(5, dtype=np.bool_)
    candidate[2] = True
    kb = np.zeros((5, 3))
    rest = np.full(4, 0.01)
    theta = np.zeros(4)
    ref = np.zeros(5)
    base = 0.9 * 1.9e7
    kappa_base = 2 * base / (MAT.youngs_modulus * MAT.radius)
    ring = np.full((5, ring_n), base)
    ring_sum = ring.sum(axis=1)
    info = np.array([0, -1], dtype=np.int64)
    inv = np.full(5, 1 / 1.9e7 ** 2)
    geo = kernels.frames_of(np.zeros((5, 3)), theta, np.zeros((4, 3)), np.zeros((4, 3)), rest.copy(),
                            kb, ref, np.ones(4, dtype=np.bool_), rest)
    instantaneous = kernels.fracture_rule(candidate, inv, 0, MAT, np.zeros((5, 1)), np.zeros(5),
                                          np.array([0, -1], dtype=np.int64))
    averaged = kernels.fracture_rule(candidate, inv, 0, MAT, ring, ring_sum, info)
    loop = rod_model().compiled()  # the default rod model's loop
    broke_paper = broke_dyn = False
    for step in range(100):
        kappa = kappa_base * (1.5 if 10 <= step < 18 else 1.0)  # 8 checks of 40 at 1.35 sigma_c
        kb[2, 0] = kappa * 0.02 / 2  # curvature 2 |kb| / l with l = 0.02
        v, _ = loop.find_fracture(instantaneous, geo)
        broke_paper |= v == 2
        v, _ = loop.find_fracture_averaged(averaged, geo, step)
        broke_dyn |= v == 2
    assert broke_paper and not broke_dyn
    # the same overstress held longer than the window breaks it
    for step in range(100, 160):
        kb[2, 0] = 1.5 * kappa_base * 0.02 / 2
        v, mean = loop.find_fracture_averaged(averaged, geo, step)
        if v == 2:
            assert mean >= 1.9e7
            break
    else:
        pytest.fail("a sustained overstress must break the joint")


# --- the minimum fragment length in arc length --------------------------------------------

def test_lambda_rule_admits_a_joint_exactly_lambda_away_on_both_sides():
    eq = equilibrium(MAT, 0.18, 0.0, n_elements=400)  # lambda = 3 cm is exactly 50 edges
    rod = eq.rod.split_at(200)
    ok = fracture_candidates(rod, 0.03)
    s = rod.arc_length
    admitted = s[ok]
    assert admitted.min() == pytest.approx(0.03) and admitted.max() == pytest.approx(0.21)
    near = np.abs(s - 0.12) < 0.03 - 1e-9
    assert not np.any(ok & near)
    assert np.any(ok & np.isclose(s, 0.09)) and np.any(ok & np.isclose(s, 0.15))
    # an opening crack already counts as a crack
    opening = fracture_candidates(eq.rod, 0.03, opening=[200])
    np.testing.assert_array_equal(opening, ok[np.r_[0:201, 202:rod.n_vertices]])


# --- resolution chosen for the user -------------------------------------------------------

def test_auto_resolution_resolves_lambda_and_the_filter_wavelength():
    model = fracture_model()
    wavelength = filter_wavelength(MAT, model)
    # omega = sqrt(EI / rho A) k^2 at the incubation period: ell = sqrt(2 pi tau c_b)
    assert wavelength == pytest.approx(np.sqrt(2 * np.pi * 1e-5 * MAT.bending_constant))
    for lam in (0.036, 0.03, 0.01, 0.005):
        n = auto_elements(MAT, lam, model)
        h = MAT.length / n
        assert n % 2 == 0 and h <= wavelength / 10 + 1e-15 and h <= lam / 20 + 1e-15
        # the smallest such even N
        assert MAT.length / (n - 2) > min(wavelength / 10, lam / 20)
        dt = auto_time_step(MAT, n, model)
        assert dt <= 0.8 * stability_limit(MAT, n) * (1 + 1e-12) and dt <= 1e-6
    assert auto_elements(MAT, 0.03, fracture_model("paper")) == 50
    assert auto_time_step(MAT, 50, fracture_model("paper")) == 1e-6


def test_results_state_their_resolution_and_a_coarse_mesh_warns():
    with pytest.warns(ResolutionWarning, match="n_elements=60 under-resolves"):
        r = cascade.predict(MAT, 300 * DEG, min_fragment_length=0.03, n_elements=60, duration=2e-5)
    s = r.summary()
    assert s["n_elements"] == 60 and s["edges_per_lambda"] == pytest.approx(7.5)
    assert s["dt_s"] == pytest.approx(auto_time_step(MAT, 60, fracture_model()))
    assert s["fracture_model"] == "dynamic" and s["incubation_time_s"] == 1e-5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        auto = cascade.predict(MAT, 300 * DEG, min_fragment_length=0.03, duration=2e-5)
        cascade.predict(MAT, 0.0, min_fragment_length=0.03, n_elements=50, fracture_model="paper",
                        duration=2e-5)
    assert auto.summary()["n_elements"] == auto_elements(MAT, 0.03, fracture_model())
    with pytest.raises(rb.ParameterError, match="dt must be <="):
        resolve(MAT, 0.03, 400, dt=1e-6)
    with pytest.raises(rb.ParameterError, match="n_elements must be 'auto' or an integer"):
        resolve(MAT, 0.03, "many")
    with pytest.raises(rb.ParameterError, match=r"crack_speed and incubation_time \(--crack-speed, --incubation-time\) apply"):
        FractureModel("paper", incubation_time=1e-6)
    with pytest.raises(rb.ParameterError, match="fracture_model must be one of"):
        fracture_model("gentle")


# --- the paper model reproduces the paper's 50-element numbers ----------------------------

def test_paper_model_at_50_elements_reproduces_the_paper_mesh_results():
    # numbers measured before the dynamic model existed (rodbreak 0.1, 50 elements, dt = 1 us)
    a = cascade.predict(MAT, 0.0, critical_stress=1.9e7, min_fragment_length=0.03, n_elements=50,
                        fracture_model="paper")
    assert a.n_fragments == 6
    assert sorted(round(e.time * 1e6) for e in a.events) == [0, 148, 148, 313, 313]
    b = cascade.predict(MAT, 0.0, critical_stress=1.9e7, min_fragment_length=0.036, n_elements=50,
                        fracture_model="paper")
    assert b.n_fragments == 4 and sorted(round(e.time * 1e6) for e in b.events) == [0, 183, 183]
    c = cascade.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, n_elements=50, fracture_model="paper")
    assert c.n_fragments == 4 and round(c.events[-1].time * 1e6) == 183
    assert c.settings["dt_s"] == 1e-6


def test_paper_model_second_crack_comes_earlier_at_every_refinement():
    # the defect the dynamic model removes: with an instantaneous cut the second crack time
    # scales with the edge length (the mesh's fastest bending waves), while the dynamic model's
    # agrees between 406 and 812 elements
    def second(n, model):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResolutionWarning)
            r = cascade.predict(MAT, 0.0, min_fragment_length=0.03, n_elements=n, fracture_model=model,
                                duration=3e-4)
        return sorted(e.time for e in r.events)[1], r.n_fragments

    paper = [second(n, "paper")[0] for n in (100, 200, 400)]
    assert paper[0] > 1.5 * paper[1] > 2.2 * paper[2]
    t406, n406 = second(406, "dynamic")
    t812, n812 = second(812, "dynamic")
    assert n406 == n812 >= 3
    assert abs(t406 - t812) < 0.05 * t812


# --- convergence reports ------------------------------------------------------------------

def test_compare_levels_flags_count_time_and_value_changes():
    base = {"n_fragments": 4, "crack_times_s": [0.0, 1e-4, 1e-4], "dt_s": 1e-7, "kappa_c_per_m": 14.0,
            "C": 1.4}
    same = dict(base, crack_times_s=[0.0, 1.03e-4, 1.03e-4])
    assert compare_levels(base, same)["ok"]
    late = dict(base, crack_times_s=[0.0, 1.2e-4, 1.2e-4])
    assert not compare_levels(base, late)["ok"] and compare_levels(base, late)["same_count"]
    more = dict(base, n_fragments=6, crack_times_s=[0.0, 1e-4, 1e-4, 2e-4, 2e-4])
    assert not compare_levels(base, more)["same_count"]
    shifted = dict(same, C=1.5)
    assert not compare_levels(base, shifted)["ok"]


def test_converge_reports_the_paper_model_as_not_converged():
    report = converge_cascade(MAT, 0.0, min_fragment_length=0.03, levels=[50, 100],
                              fracture_model="paper", duration=4e-4)
    assert not report.converged and "crack times change" in report.verdict
    assert [r["n_elements"] for r in report.rows] == [50, 100]
    table = report.table()
    assert list(table["n_elements"]) == [50, 100] and "max_time_change" in table
    with pytest.raises(rb.ParameterError, match="levels"):
        converge(lambda n: None, [100, 50])


def test_converge_cli_writes_table_report_and_figure(tmp_path, capsys):
    import json

    from rodbreak.cli import main

    code = main(["converge", "--twist", "300deg", "--min-fragment-length", "3cm", "--levels", "100,200",
                 "--duration", "0.2ms", "--out", str(tmp_path), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    report = json.loads(out.out)
    assert [lvl["n_fragments"] for lvl in report["levels"]] == [2, 2] and report["converged"]
    for name in ("convergence.csv", "convergence.json", "convergence.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert main(["converge", "--levels", "100,x"]) == 2
    assert "--levels must be a comma list" in capsys.readouterr().err


# --- refinement ladders (slow) ------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("twist_deg", [0, 180, 300])
@pytest.mark.parametrize("lam", [0.03, 0.036])
def test_dynamic_model_outcomes_converge_with_the_mesh(twist_deg, lam):
    report = converge_cascade(MAT, twist_deg * DEG, min_fragment_length=lam, levels=[203, 406, 812])
    fine = report.rows[-1]
    assert report.converged, report.verdict
    assert report.rows[-2]["n_fragments"] == fine["n_fragments"]
    assert fine["max_time_change"] is None or fine["max_time_change"] < 0.05
    if twist_deg == 0:
        assert fine["n_fragments"] >= 3  # Feynman
    if twist_deg == 300:
        assert fine["n_fragments"] == 2  # twist-controlled binary fracture
    # the automatic mesh is the level that converged
    auto = cascade.predict(MAT, twist_deg * DEG, min_fragment_length=lam)
    assert auto.n_fragments == fine["n_fragments"]


@pytest.mark.slow
def test_dynamic_model_outcome_does_not_depend_on_the_time_step():
    a = cascade.predict(MAT, 0.0, min_fragment_length=0.03)
    b = cascade.predict(MAT, 0.0, min_fragment_length=0.03, dt=a.settings["dt_s"] / 2)
    ra, rb_ = level_row(a), level_row(b)
    assert compare_levels(ra, rb_)["ok"], (ra, rb_)


def test_sweep_configs_take_the_fracture_model_and_auto_elements():
    from rodbreak.cli import UserError, sweep_points

    points = sweep_points({"protocol": "twist", "grid": {"incubation_time": ["5 us", "10 us"]},
                           "fixed": {"n_elements": "auto", "crack_speed": "450 m/s",
                                     "fracture_model": "dynamic", "end_distance": "20 cm"}})
    assert [p["incubation_time"] for p in points] == pytest.approx([5e-6, 1e-5])
    assert points[0]["n_elements"] == "auto" and points[0]["crack_speed"] == pytest.approx(450.0)
    both = sweep_points({"protocol": "twist", "grid": {"fracture_model": ["dynamic", "paper"]},
                         "fixed": {"n_elements": 50, "end_distance": "20 cm"}})
    assert [p["fracture_model"] for p in both] == ["dynamic", "paper"]
    with pytest.raises(UserError, match=r"apply to fracture_model='dynamic' \(--fracture-model dynamic\) only"):
        sweep_points({"protocol": "twist", "fixed": {"fracture_model": "paper", "crack_speed": "450 m/s",
                                                     "end_distance": "20 cm"}})
    with pytest.raises(UserError, match="n_elements must be 'auto' or an integer"):
        sweep_points({"protocol": "twist", "fixed": {"n_elements": "fine"}})
