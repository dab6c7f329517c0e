"""The resource planner (rodbreak.solvers.resources): work that would not fit the machine is refused on
every command before any statics or dynamics, in one line naming the option that makes it fit;
its estimates match what a run holds; what it accepts runs as before."""

import math
import os
import time
from dataclasses import replace

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers import cascade, resources, statics
from rodbreak import cli
from rodbreak.model import fracture
from rodbreak.experiments import impact, protocols, release
from rodbreak.model.fracture import fracture_model
from rodbreak.rods.der.resolution import resolve
from rodbreak.solvers import driver

MAT = rb.spaghetti()


@pytest.fixture
def no_work(monkeypatch):
    """Every way into statics or dynamics raises: a refusal must come before any of them."""

    def started(*args, **kwargs):
        raise AssertionError("work started before the refusal")

    for module, name in ((statics, "loaded_equilibrium"), (statics, "fracture_end_distance"),
                         (statics, "equilibrium"), (protocols, "fracture_end_distance"),
                         (protocols, "equilibrium"), (protocols, "run_cascade"), (impact, "run_cascade"),
                         (cascade.experiments, "run_cascade"), (release, "release_cut"), (driver.Driver, "call"),
                         (driver.Driver, "call_each")):
        monkeypatch.setattr(module, name, started)
    monkeypatch.setattr(release.Release, "_held_shape", started)


@pytest.fixture
def warm(monkeypatch):
    """One refused command first, so that the timed calls do not pay the imports of a first call;
    the kernels taken as compiled (with a cold numba cache the commands announce the compile
    first, a progress line that is not the refusal's)."""
    monkeypatch.setattr(cli.progress, "kernels_cached", lambda: True)
    cli.main(["run", "--dt", "1e-12s", "--quiet"])


def _refused(capfd, *args) -> tuple[int, str, float]:
    """(exit code, stderr, seconds) of an in-process `rodbreak args...`."""
    capfd.readouterr()
    start = time.perf_counter()
    code = cli.main([str(a) for a in args])
    seconds = time.perf_counter() - start
    return code, capfd.readouterr().err, seconds


CASES = [
    (("run", "--dt", "1e-12s"), "incubation-time window 91 GiB", ": raise --dt or lower --incubation-time"),
    (("run", "--dt", "1e-15s"), "1e+10 slots of 407 vertices", ": raise --dt"),
    (("run", "--incubation-time", "1000s"), "--incubation-time must be in [0, 2 ms]", "got 1e+03 s"),
    (("run", "--crack-speed", "1e-9m/s"), "--crack-speed must be in [0.7, 914.2] m/s", "got 1e-09 m/s"),
    (("run", "--crack-speed", "2km/s"), "--crack-speed must be in (0, 914.2] m/s", "got 2000 m/s"),
    (("run", "--duration", "1000s"), "the history would take", ": raise --sample-interval or shorten --duration"),
    (("release", "--curvature", "10", "--duration", "1e6s"), "history would take", ": shorten --duration"),
    (("impact", "--speed", "1e-6m/s"), "1.17e+12 time steps", ": raise --speed or shorten --duration"),
    (("converge", "--duration", "1e6s"), "history would take", ": shorten --duration"),
    (("converge", "--levels", "100,200,20000"), "20001 vertices", "lower --levels"),
]


@pytest.mark.parametrize("args, what, how", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_work_that_would_not_fit_is_refused_before_it_starts(capfd, warm, no_work, args, what, how):
    code, err, seconds = _refused(capfd, *args)
    assert code == 2 and err.count("\n") == 1 and err.startswith("rodbreak: error: "), err
    assert what in err and how in err, err
    assert "Traceback" not in err and seconds < 0.5


def test_converge_names_only_its_own_options(capfd, warm, no_work):
    _, err, _ = _refused(capfd, "converge", "--duration", "1e6s")
    assert "--sample-interval" not in err and "--dt" not in err


def test_a_quench_too_fast_for_the_machine_is_refused_before_its_first_point(capfd, warm, no_work, tmp_path):
    out = tmp_path / "quench"
    code, err, seconds = _refused(capfd, "quench", "--out", out, "--speeds", "1mm/s,2mm/s,1e9m/s")
    assert code == 2 and err.count("\n") == 1 and "--speeds" in err and seconds < 0.5, err
    assert "20001 vertices" in err and err.rstrip().endswith(": lower --speeds")
    assert not list(out.rglob("results.csv")) and not list(out.rglob("*.json"))


def test_a_sweep_names_its_config_keys(capfd, warm, no_work, tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "twist"\n[fixed]\nend_distance = "18 cm"\ndt = "1e-12 s"\n')
    code, err, seconds = _refused(capfd, "sweep", config, "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1 and seconds < 0.5, err
    assert "sweep config: point 0:" in err and ": raise dt or lower incubation_time" in err and "--dt" not in err
    assert not (tmp_path / "out" / "results.csv").exists()


def test_the_api_refuses_alike_and_names_parameter_and_flag(no_work):
    with pytest.raises(rb.ParameterError, match=r"incubation-time window .*: raise dt \(--dt\)"):
        cascade.predict(MAT, 0.0, dt=1e-12)
    with pytest.raises(rb.ParameterError, match=r"the quench would need .*: lower speed \(--speed\)"):
        rb.Quench(MAT, 1e9).run()
    with pytest.raises(rb.ParameterError, match=r"the impact would take 1.17e\+12 time steps"):
        impact.Impact(MAT, 1e-6).run()
    with pytest.raises(rb.ParameterError, match=r"the release.*history would take|history would take"):
        rb.Release(MAT, curvature=10.0, duration=1e6).run()
    with pytest.raises(rb.ParameterError, match=r"the quench would need"):
        protocols.validate_point({"protocol": "quench", "speed": 1e9})
    with pytest.raises(rb.ParameterError, match=r"the run would take 2e\+09 time steps .* limit of 1e\+09"):
        rb.simulate(rb.Rod.straight(MAT, 20), (), n_steps=2 * 10 ** 9, dt=1e-6, sample_interval=1.0)
    rods = [rb.Rod.straight(MAT, 50)] * 50  # each fits, the ensemble would take 30 h
    with pytest.raises(rb.ParameterError, match=r"about 30.1 h \(5e\+08 steps of 2550 vertices"):
        rb.simulate_many(rods, (), n_steps=5 * 10 ** 8, dt=1e-6, sample_interval=1.0)


def test_expected_wall_time_over_a_day_is_refused():
    plan = resources.cascade_plan(MAT, 20001, 1e-10, 0.02, 1e-3, fracture_model("paper"), 0.03, measure_C=False)
    assert plan.n_steps == 2 * 10 ** 8 <= resources.MAX_STEPS
    assert plan.wall_seconds == pytest.approx(2e8 * 20001 * resources.SECONDS_PER_VERTEX_STEP)
    with pytest.raises(rb.ParameterError, match=r"about 94.4 h .* more than the 24 h limit: raise dt \(--dt\)"):
        resources.check_plan(plan)


def test_the_machine_bounds_the_memory_of_a_run(monkeypatch):
    res = resolve(MAT, 0.03, "auto", 1e-10)
    plan = cascade.check_run_size(res, {}, MAT, None, 0.03)  # fits here: about 1 GB of window
    assert plan.window_slots == 10 ** 5 and plan.window_bytes == pytest.approx(8 * 3 * 407 * 1e5)
    monkeypatch.setattr(resources, "machine_memory", lambda: 2.0 ** 30)
    with pytest.raises(rb.ParameterError, match=r"more than 50% of this machine's 1 GiB: raise dt"):
        cascade.check_run_size(res, {}, MAT, None, 0.03)
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert 0 < resources.machine_memory() <= total


def test_crack_and_incubation_times_are_bounded_by_the_material_and_the_run():
    top = MAT.rayleigh_wave_speed
    assert fracture.FractureModel(crack_speed=top).speed(MAT) == top
    with pytest.raises(rb.ParameterError, match=r"crack_speed \(--crack-speed\) must be in \(0, 914.2\] m/s"):
        fracture.FractureModel(crack_speed=1.01 * top).speed(MAT)
    slowest = 2 * MAT.radius / 2e-3
    for model in (fracture_model(crack_speed=slowest), fracture_model(incubation_time=2e-3)):
        cascade.check_run_size(resolve(MAT, 0.03, "auto", None, model), {}, MAT, model, 0.03)
    for model, needle in ((fracture_model(crack_speed=0.99 * slowest), r"must be in \[0.7, 914.2\] m/s"),
                          (fracture_model(incubation_time=2.1e-3), r"must be in \[0, 2 ms\]")):
        with pytest.raises(rb.ParameterError, match=needle):
            cascade.check_run_size(resolve(MAT, 0.03, "auto", None, model), {}, MAT, model, 0.03)
    with pytest.raises(rb.ParameterError, match=r"duration 1 us is shorter than the crack opening time 2 r / "
                                                r"crack speed = 3.06 us"):
        cascade.check_run_size(resolve(MAT, 0.03), {"duration": 1e-6}, MAT, None, 0.03)


def test_estimates_match_the_arrays_a_run_holds():
    rod = rb.Rod.straight(MAT, 30)
    run = rb.simulate(rod, (), n_steps=500, dt=1e-6, sample_interval=1e-5)
    plan = resources.dynamics_plan(31, 1e-6, 500, 10)
    arrays = (run.times, run.positions, run.twist, run.curvature, run.twist_density, run.energies)
    assert plan.n_samples == run.n_samples == 51 and plan.history_bytes == sum(a.nbytes for a in arrays)
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=50)
    result = cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=1e-6, fracture_model="paper",
                                 stop_when_done=False, duration=5e-4)
    plan = resources.cascade_plan(MAT, 51, 1e-6, 5e-4, 1e-5, fracture_model("paper"), 0.036)
    held = sum(getattr(result, name).nbytes for name in
               ("times", "positions", "twist", "curvature", "twist_density", "energies", "stress"))
    assert replace(plan, n_cracks=len(result.events)).history_bytes == held  # 3 cracks, 3 more vertices
    assert plan.n_cracks == 5 and plan.history_bytes == pytest.approx(held, rel=0.05) and plan.history_bytes >= held
    assert plan.history_peak_bytes > 2.5 * plan.history_bytes  # the copies while the stretches merge
    freed = rb.Release(MAT, curvature=10.0, n_elements=40, duration=2e-4, fracture_model="paper")
    plan, dynamics = freed.plan(), freed.run().dynamics
    assert plan.n_samples == pytest.approx(dynamics.n_samples, abs=2) and plan.n_steps == dynamics.n_steps
    arrays = (dynamics.times, dynamics.positions, dynamics.twist, dynamics.curvature, dynamics.twist_density,
              dynamics.energies)
    assert sum(a.nbytes for a in arrays) == pytest.approx(plan.history_bytes, rel=0.05)


def test_the_companion_run_samples_as_before():
    def before(n_steps, n_vertices, window):  # cascade.run.binary_fracture_ratio until the planner
        every = int(np.ceil(n_steps * n_vertices * 8 / cascade.C_HISTORY_BYTES))
        return max(1, min(every, window // 10)) if window > 1 else 1

    for args in ((4000, 407, 40), (10 ** 9, 407, 10 ** 7), (10 ** 8, 51, 1), (10 ** 6, 20001, 97000), (1, 3, 2)):
        assert resources.companion_every(*args) == before(*args)


def test_what_the_planner_accepts_runs_as_before(monkeypatch):
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=50)

    def cascade_run():
        return cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=1e-6, fracture_model="paper",
                                   duration=3e-4)

    planned = cascade_run()
    monkeypatch.setattr(cascade.run, "check_plan", lambda plan: plan)
    unplanned = cascade_run()
    assert [e.as_dict() for e in planned.events] == [e.as_dict() for e in unplanned.events]
    np.testing.assert_array_equal(planned.positions, unplanned.positions)
    np.testing.assert_array_equal(planned.energies, unplanned.energies)


def test_every_protocol_at_its_defaults_fits_in_seconds():
    plans = [cascade.check_run_size(resolve(MAT, 0.03), {}, MAT, None, 0.03),
             impact.Impact(MAT, 30.0).plan(), rb.Release(MAT, curvature=10.0).plan(),
             rb.Release(MAT, end_distance=0.18, mode="end").plan()]
    plans += [rb.Quench(MAT, v).plan() for v in (1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 5e-1)]
    for plan in plans:
        assert resources.check_plan(plan) is plan
        assert plan.wall_seconds < 60 and plan.memory_bytes < 2 ** 30, plan
    assert plans[0].n_steps == round(2e-3 / plans[0].dt) and plans[0].n_vertices == 407
    assert math.isclose(plans[0].wall_seconds, (plans[0].n_steps + plans[0].companion_steps) * 407 * 85e-9)


def test_an_impact_sweep_is_planned_point_by_point_before_the_first(capfd, warm, no_work, tmp_path):
    out = tmp_path / "impact"
    code, err, seconds = _refused(capfd, "impact", "--speed", "1e-6m/s,1m/s,2m/s", "--out", out)
    assert code == 2 and err.count("\n") == 1 and seconds < 0.5, err
    assert "--speed: point 0 (speed=1e-06): the impact would take 1.17e+12 time steps" in err
    assert not out.exists()


def test_a_release_cut_is_bounded_before_it_grows(no_work):
    rod = release.arc(MAT, 10.0, 40)
    with pytest.raises(rb.ParameterError, match=r"the release would take 1e\+12 time steps"):
        cascade.release_cut(rod, (rb.Clamped("start"), rb.Clamped("end")), 20, 1e6, 1e-6, 10 ** 9, 0.0)
    with pytest.raises(rb.ParameterError, match=r"history would take .* \(1e\+08 samples of 41 vertices\)"):
        cascade.release_cut(rod, (rb.Clamped("start"), rb.Clamped("end")), 20, 1e2, 1e-6, 1, 0.0)
    with pytest.raises(rb.ParameterError, match=r"duration 1 us is shorter than the crack opening time .* = 3 us"):
        cascade.release_cut(rod, (rb.Clamped("start"), rb.Clamped("end")), 20, 1e-6, 1e-7, 1, 3e-6)


def test_a_phase_diagram_too_fine_for_the_machine_names_lambda(capfd, warm, no_work, tmp_path):
    out = tmp_path / "phase"
    code, err, seconds = _refused(capfd, "phase-diagram", "--out", out, "--min-fragment-length", "0.1mm")
    assert code == 2 and err.count("\n") == 1 and seconds < 0.5, err
    assert "20001 vertices" in err and err.rstrip().endswith(": raise --min-fragment-length") and not out.exists()


def test_the_library_impact_sweep_plans_every_speed_first(no_work):
    with pytest.raises(rb.ParameterError, match=r"the impact would take 1.17e\+12 time steps"):
        impact.impact_sweep(MAT, [30.0, 20.0, 1e-6], samples=1)
