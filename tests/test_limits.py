"""Limits checked before any work, interruptible compiled loops, contradictory options, strict outputs."""

import json
import time
from pathlib import Path

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers import driver
from rodbreak.solvers import cascade, dynamics
from rodbreak import cli
from rodbreak.output import io

MAT = rb.spaghetti()


def test_compiled_loop_in_chunks_gives_the_same_cascade_and_run(monkeypatch):
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=50)
    whole = cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=1e-6, fracture_model="paper",
                                stop_when_done=False, duration=5e-4)
    free = rb.simulate(eq.rod, eq.boundary, n_steps=3000, dt=1e-6, sample_interval=1e-5)
    monkeypatch.setattr(driver, "CHUNK_VERTEX_STEPS", 1)  # 1000-step chunks
    assert driver.chunk_steps(51) == 1000
    parts = cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=1e-6, fracture_model="paper",
                                stop_when_done=False, duration=5e-4)
    assert [e.as_dict() for e in parts.events] == [e.as_dict() for e in whole.events]
    np.testing.assert_array_equal(parts.times, whole.times)
    np.testing.assert_array_equal(parts.positions, whole.positions)
    np.testing.assert_array_equal(parts.energies, whole.energies)
    chunked = rb.simulate(eq.rod, eq.boundary, n_steps=3000, dt=1e-6, sample_interval=1e-5)
    np.testing.assert_array_equal(chunked.times, free.times)
    np.testing.assert_array_equal(chunked.positions, free.positions)
    np.testing.assert_array_equal(chunked.energies, free.energies)


def test_oversized_histories_are_refused_before_any_statics():
    start = time.perf_counter()
    with pytest.raises(rb.ParameterError, match=r"history would take .* GiB .*--sample-interval"):
        cascade.predict(MAT, 0.0, min_fragment_length=0.03, duration=1000.0)
    with pytest.raises(rb.ParameterError, match=r"history would take"):
        cascade.replay(MAT, 0.18, 0.0, min_fragment_length=0.03, duration=10.0, sample_interval=None)
    assert time.perf_counter() - start < 1.0  # no equilibrium was solved
    rod = rb.Rod.straight(MAT, 50)
    with pytest.raises(rb.ParameterError, match=r"history would take"):
        rb.simulate(rod, (), n_steps=10 ** 9, dt=1e-6, sample_interval=1e-6)
    # a long run with sparse samples is fine
    dynamics.check_history_memory(407, 10 ** 4)


def test_seeds_and_twists_past_yield_are_refused_in_every_mode():
    with pytest.raises(rb.ParameterError, match=r"seed must be an integer in \[0, 2\^63\)"):
        cascade.replay(MAT, 0.18, 0.0, min_fragment_length=0.03, n_elements=50, fracture_model="paper",
                       strength_disorder=0.02, seed=-1)
    with pytest.raises(rb.ParameterError, match="seed must be"):
        cascade.check_seed(2.5)
    assert cascade.check_seed(np.int64(7)) == 7 and cascade.check_seed(None) is None
    # replay: a twist past torsional yield of the material's sigma_c would break the rod unbent
    with pytest.raises(rb.ParameterError, match=r"twist must be in .*361.2 deg"):
        cascade.replay(MAT, 0.18, np.radians(400), min_fragment_length=0.03)
    with pytest.raises(rb.ParameterError, match=r"twist must be in"):
        cascade.predict(MAT, np.radians(400), min_fragment_length=0.03)


def _cli(capfd, *args):
    code = cli.main([str(a) for a in args])
    out = capfd.readouterr()
    return code, out.out, out.err


def test_contradictory_or_inert_options_are_refused(capfd, tmp_path):
    code, _, err = _cli(capfd, "run", "--end-distance", "18cm", "--critical-stress", "19MPa")
    assert code == 2 and err.count("\n") == 1 and "not both" in err
    config = tmp_path / "c.toml"
    config.write_text('end-distance = "18 cm"\ncritical-stress = "19 MPa"\n')
    code, _, err = _cli(capfd, "run", "--config", config)
    assert code == 2 and "not both" in err
    code, _, err = _cli(capfd, "run", "--movie", "--end-distance", "18cm")
    assert code == 2 and err.count("\n") == 1 and "--output" in err


def test_shape_flags_a_state_above_sigma_c(capfd):
    code, out, err = _cli(capfd, "shape", "--end-distance", "12cm", "--elements", "50", "--json")
    report = json.loads(out)
    assert code == 0 and report["above_critical_stress"] is True
    assert report["peak_stress_pa"] > report["critical_stress_pa"] == MAT.critical_stress
    assert "above sigma_c" in err and err.count("\n") == 1
    code, out, err = _cli(capfd, "shape", "--end-distance", "22cm", "--elements", "50", "--json")
    assert code == 0 and json.loads(out)["above_critical_stress"] is False and err == ""


def test_verbose_is_accepted_after_the_subcommand(capfd):
    code, _, err = _cli(capfd, "shape", "--end-distance", "30cm", "--verbose")
    assert code == 2 and "Traceback" in err and err.strip().endswith("got 0.3")
    code, _, err = _cli(capfd, "shape", "--end-distance", "30cm")
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1


def test_json_outputs_are_strict(capfd, tmp_path):
    payload = {"a": float("nan"), "b": [np.float64(np.inf), 1.0], "c": np.arange(2), "d": tmp_path}
    assert io.json_ready(payload) == {"a": None, "b": [None, 1.0], "c": [0, 1], "d": str(tmp_path)}
    cli.emit(payload, True, "")
    assert json.loads(capfd.readouterr().out)["a"] is None
    path = io.dump_json(payload, tmp_path / "x.json")
    assert "NaN" not in path.read_text() and json.loads(path.read_text())["b"] == [None, 1.0]


def test_run_output_folder_appears_only_when_complete(capfd, tmp_path, monkeypatch):
    args = ["run", "--end-distance", "18cm", "--elements", "50", "--fracture-model", "paper",
            "--duration", "0.1ms", "--json", "--output"]
    target = tmp_path / "run"
    code, out, _ = _cli(capfd, *args, target)
    assert code == 0 and sorted(p.name for p in target.iterdir()) == [".rodbreak-files.json", "cascade.vtkhdf",
                                                                       "summary.json", "trajectory.h5"]
    assert all(Path(f).exists() for f in json.loads(out)["files"])

    def broken(*a, **k):
        raise OSError(28, "No space left on device", str(tmp_path / "x"))

    monkeypatch.setattr(io, "write_vtk_series", broken)
    code, _, err = _cli(capfd, *args, target)
    assert code == 2 and "No space left" in err
    # the complete folder from before is untouched, and no partial folder is left beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert (target / "summary.json").exists()
    code, _, _ = _cli(capfd, *args, tmp_path / "fresh")
    assert code == 2 and not (tmp_path / "fresh").exists()



def test_usage_errors_are_one_line(capfd):
    for args, text in ((["run", "--seed", "abc"], "--seed"), (["run", "--bogus", "1"], "No such option"),
                       (["phase-diagram", "--out", "x", "--samples", "2.7"], "--samples")):
        code, _, err = _cli(capfd, *args)
        assert code == 2 and err.count("\n") == 1 and text in err and "Usage" not in err


def test_ctrl_c_stops_a_run_within_a_second_with_exit_130(capfd):
    import signal
    import threading

    # binary fracture leaves two pieces that could still break, so the cascade runs its whole
    # duration: 10 s of rod time at 1 us steps, about 40 s of work
    args = ["run", "--end-distance", "22.1cm", "--twist", "300deg", "--elements", "50",
            "--fracture-model", "paper", "--sample-interval", "1ms", "--json", "--duration"]
    assert _cli(capfd, *args, "1ms")[0] == 0  # compiled and warm
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        signal.raise_signal(signal.SIGINT)  # handled in the main thread, inside the compiled loop

    # Ctrl-C raises KeyboardInterrupt even where the test run was started with SIGINT ignored
    # (a background job)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, interrupt)
    timer.start()
    try:
        code, _, err = _cli(capfd, *args, "10s")
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert sent and time.perf_counter() - sent[0] < 1.0
    assert code == 130 and "interrupted" in err and err.count("\n") == 1


def test_a_sigma_c_below_the_barely_bent_rods_stress_is_refused():
    with pytest.raises(rb.ParameterError, match=r"sigma_c must be > .* barely bent rod"):
        cascade.predict(MAT, 0.0, critical_stress=1.0, min_fragment_length=0.03, n_elements=50,
                        fracture_model="paper")
