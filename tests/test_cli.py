"""The rodbreak command end to end, in subprocesses, as a user runs it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "examples" / "data"


def rodbreak(*args, cwd=None, timeout=600):
    """Run `python -m rodbreak args...`; returns the completed process."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run([sys.executable, "-m", "rodbreak", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=timeout)


def run_json(*args, **kwargs) -> dict:
    out = rodbreak(*args, "--json", **kwargs)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_run_replay_feynman_and_binary():
    weak = run_json("run", "--twist", "0deg", "--end-distance", "18cm", "--min-fragment-length", "3.6cm")
    for key in ("n_fragments", "fragment_lengths_m", "events", "kappa_c_per_m", "sigma_c_pa", "C"):
        assert key in weak
    assert all({"time_s", "position_m", "stress_pa"} <= set(e) for e in weak["events"])
    assert weak["n_fragments"] > 2
    assert sum(weak["fragment_lengths_m"]) == pytest.approx(0.24)
    # twisted by 360 degrees, the rod breaks barely bent (the paper: D about 23.5 cm) and in two
    strong = run_json("run", "--twist", "360deg", "--end-distance", "23.5cm", "--min-fragment-length", "3.6cm")
    assert strong["n_fragments"] == 2


def test_run_predict_with_config_and_outputs(tmp_path):
    config = tmp_path / "experiment.toml"
    config.write_text('twist = "320 deg"\ncritical-stress = "19 MPa"\nmin-fragment-length = "3 cm"\n'
                      'sample-interval = "50 us"\nduration = "1 ms"\n')
    out = tmp_path / "run"
    summary = run_json("run", "--config", config, "--output", out, "--movie")
    assert summary["n_fragments"] == 2 and summary["sigma_c_pa"] == pytest.approx(1.9e7)
    names = {Path(f).name for f in summary["files"]}
    assert {"summary.json", "trajectory.h5", "cascade.pvd", "cascade.mp4", "cascade.gif"} <= names
    from rodbreak import io

    trajectory = io.load_trajectory(out / "trajectory.h5")
    assert trajectory.n_fragments == 2 and trajectory.positions.shape[0] == len(trajectory.times)
    assert json.loads((out / "summary.json").read_text())["n_fragments"] == 2
    # flags win over the config file
    again = run_json("run", "--config", config, "--twist", "0deg")
    assert again["n_fragments"] > 2


def test_shape_json_and_figure(tmp_path):
    shape = run_json("shape", "--end-distance", "18cm", "--twist", "0deg", "--figure", tmp_path / "shape.png")
    for key in ("kappa_max_per_m", "end_distance_m", "twist_rad", "energy_j", "end_force_n"):
        assert key in shape
    from rodbreak.elastica import solve_end_distance

    elastica = solve_end_distance(0.18, 0.24)
    assert shape["kappa_max_per_m"] == pytest.approx(elastica.kappa_max, rel=3e-3)
    assert (tmp_path / "shape.png").stat().st_size > 10_000


def test_sweep_resumes_and_phase_diagram_and_quench(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "twist"\n[grid]\ntwist = "0deg:300deg:3"\nend_distance = ["19cm", "22.5cm"]\n'
                      '[fixed]\nmin_fragment_length = "3cm"\n')
    first = run_json("sweep", config, "--out", tmp_path / "sweep", "--workers", "2")
    assert first["points"] == 6 and first["errors"] == 0
    stamp = (tmp_path / "sweep" / "results.csv").read_text()
    second = run_json("sweep", config, "--out", tmp_path / "sweep", "--workers", "1")
    assert second == first and (tmp_path / "sweep" / "results.csv").read_text().count("\n") == stamp.count("\n")
    phase = run_json("phase-diagram", "--out", tmp_path / "pd", "--twist", "0deg,320deg",
                     "--end-distance", "19cm,23cm", "--workers", "2")
    assert phase["points"] == 4 and 1.3 < phase["C"] < 1.7
    assert (tmp_path / "pd" / "phase_diagram.png").exists() and (tmp_path / "pd" / "phase_diagram.pdf").exists()
    quench = run_json("quench", "--out", tmp_path / "q", "--speeds", "1mm/s,30mm/s,0.5m/s",
                      "--samples", "1", "--workers", "2")
    assert quench["length_exponent"] == pytest.approx(-0.25, abs=0.05)
    assert quench["number_exponent"] > 0


def test_calibrate_bench_files(tmp_path):
    out = run_json("calibrate", "--calipers", DATA / "calipers.csv", "--buckling", DATA / "buckling.csv",
                   "--weighing", DATA / "weighing.csv", "--pendulum", DATA / "pendulum.csv",
                   "--inertia", "2e-6 kg*m^2", "--trials", DATA / "trials.csv", "--output", tmp_path)
    constants = out["constants"]
    assert constants["youngs_modulus"]["value"] == pytest.approx(3.8e9, rel=0.1)
    assert 0 < constants["poisson_ratio"]["stderr"] < 0.2
    assert len(out["trials"]) == 13 and all(t["kappa_c_per_m"] > 0 for t in out["trials"])
    assert (tmp_path / "trials_kappa.csv").exists() and (tmp_path / "constants.csv").exists()


@pytest.mark.slow
def test_reproduce_quick(tmp_path):
    report = run_json("reproduce", "--out", tmp_path, timeout=900)
    assert report["phase_diagram"]["theory_agreement"] > 0.9
    assert [c["n_fragments"] > 2 for c in report["cascades"]] == [True, False]
    for name in ("phase_diagram/phase_diagram.png", "quench/quench_scaling.pdf",
                 "cascades/cascade_0deg.mp4", "cascades/cascade_360deg.gif", "report.json"):
        assert (tmp_path / name).exists(), name


BAD = [
    (["run", "--end-distance", "30cm"], "end_distance"),
    (["run", "--end-distance", "18kg"], "--end-distance must be a length"),
    (["run", "--twist", "abc"], "--twist must be an angle"),
    (["run", "--twist", "400deg", "--critical-stress", "19MPa"], "twist must be in"),
    (["run", "--end-distance", "18cm", "--poisson-ratio", "0.7"], "poisson_ratio"),
    (["run", "--end-distance", "18cm", "--radius", "-1mm"], "radius"),
    (["run", "--end-distance", "18cm", "--min-fragment-length", "30cm"], "min_fragment_length"),
    (["run", "--end-distance", "18cm", "--criterion", "tresca"], "criterion"),
    (["run", "--end-distance", "18cm", "--dt", "1ms"], "dt must be <="),
    (["run", "--end-distance", "18cm", "--material", "glass"], "material must be one of"),
    (["run", "--config", "missing.toml"], "config file not found"),
    (["shape", "--twist", "10deg"], "--end-distance is required"),
    (["quench", "--out", "q", "--speeds", "1mm/s,2mm/s"], "at least 3"),
    (["calibrate", "--pendulum", str(DATA / "pendulum.csv")], "--inertia is required"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, args, message):
    out = rodbreak(*args, cwd=tmp_path)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rodbreak: error:") and message in lines[0]


@pytest.mark.parametrize("content, message", [
    ('twist = "90 deg"\nbogus = 1\n', "unknown key(s) bogus; valid keys: twist"),
    ('twist = "90 deg\n', "not valid TOML"),
    ('end-distance = "18 s"\n', "--end-distance must be a length"),
    ('end-distance = "18 cm"\nelements = 1\n', "n_elements"),
    ('import os\n', "not valid TOML"),
])
def test_bad_config_is_one_line_and_exit_code_2(tmp_path, content, message):
    path = tmp_path / "c.toml"
    path.write_text(content)
    out = rodbreak("run", "--config", path, cwd=tmp_path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines


def test_unknown_option_is_a_usage_error_and_verbose_shows_details(tmp_path):
    out = rodbreak("run", "--bogus", "1")
    assert out.returncode == 2 and "No such option" in out.stderr
    verbose = rodbreak("--verbose", "run", "--end-distance", "30cm")
    assert verbose.returncode == 2 and "Traceback" in verbose.stderr
    assert verbose.stderr.strip().splitlines()[-1].startswith("rodbreak: error:")
