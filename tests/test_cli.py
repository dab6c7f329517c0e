"""The rodbreak command end to end, as a user runs it, but in this process.

Each call goes through `rodbreak.cli.main(argv)` (what `python -m rodbreak` and the `rodbreak`
console script call) with stdout/stderr captured at the file-descriptor level (capfd), so what a
shell would see is what is asserted: the exit code, stdout and stderr. Starting a fresh
interpreter per call (numba and friends) cost about 2.5 s a call. Only
test_python_dash_m_reaches_the_shell still starts one.
"""

import json
import logging
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

from rodbreak import cli

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "examples" / "data"

@dataclass
class Ran:
    """What a shell sees of one rodbreak call (the fields of subprocess.CompletedProcess used here)."""

    returncode: int
    stdout: str
    stderr: str


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """warnings.showwarning as a plain interpreter has it: the formatted warning on stderr."""
    (file or sys.stderr).write(warnings.formatwarning(message, category, filename, lineno, line))


class _AsInAFreshInterpreter:
    """Warnings and log records reach stderr as they would in `python -m rodbreak`.

    Under pytest, warnings are recorded by pytest (not printed) and log records go to pytest's
    handlers (so logging's last-resort stderr handler is never used); a bare interpreter prints
    both on stderr, and a test of "one line on stderr" must see them.
    """

    def __enter__(self):
        self._warnings = warnings.catch_warnings()
        self._warnings.__enter__()  # also forgets which warnings were already shown
        warnings.resetwarnings()  # Python's default filters (no -W, no PYTHONWARNINGS)
        for category in (ResourceWarning, ImportWarning, PendingDeprecationWarning, DeprecationWarning):
            warnings.simplefilter("ignore", category)
        warnings.filterwarnings("default", category=DeprecationWarning, module="__main__")
        warnings.showwarning = _show_warning
        root = logging.getLogger()
        self._last_resort = None
        if logging.lastResort is not None and logging.lastResort not in root.handlers:
            self._last_resort = logging.lastResort  # WARNING and above, on the current sys.stderr
            root.addHandler(self._last_resort)
        return self

    def __exit__(self, *exc):
        if self._last_resort is not None:
            logging.getLogger().removeHandler(self._last_resort)
        self._warnings.__exit__(*exc)
        return False


@pytest.fixture
def rodbreak(capfd):
    """rodbreak(*args) -> Ran: `rodbreak args...` run in this process, as a shell would see it."""

    def call(*args) -> Ran:
        capfd.readouterr()  # drop anything printed before this call
        try:
            with _AsInAFreshInterpreter():
                code = cli.main([str(a) for a in args])
        except SystemExit as exc:  # as sys.exit(main()) in __main__.py would end the process
            code = exc.code
        captured = capfd.readouterr()
        return Ran(0 if code is None else code, captured.out, captured.err)

    return call


@pytest.fixture
def run_json(rodbreak):
    """run_json(*args) -> dict: the parsed --json output of a successful `rodbreak args... --json`."""

    def call(*args) -> dict:
        out = rodbreak(*args, "--json")
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    return call


def test_run_replay_feynman_and_binary(run_json):
    weak = run_json("run", "--twist", "0deg", "--end-distance", "18cm", "--min-fragment-length", "3.6cm")
    for key in ("n_fragments", "fragment_lengths_m", "events", "kappa_c_per_m", "sigma_c_pa", "C"):
        assert key in weak
    assert all({"time_s", "position_m", "stress_pa"} <= set(e) for e in weak["events"])
    assert weak["n_fragments"] > 2 and weak["mode"] == "replay"   # sigma_c_pa is then an output
    assert sum(weak["fragment_lengths_m"]) == pytest.approx(0.24)
    # twisted by 300 degrees, the rod breaks barely bent (D = 22.1 cm at sigma_c = 19 MPa) and in two
    strong = run_json("run", "--twist", "300deg", "--end-distance", "22.1cm", "--min-fragment-length", "3.6cm")
    assert strong["n_fragments"] == 2
    assert strong["n_elements"] >= 400 and strong["edges_per_lambda"] >= 20


def test_run_predict_with_config_and_outputs(run_json, tmp_path):
    config = tmp_path / "experiment.toml"
    config.write_text('twist = "320 deg"\ncritical-stress = "19 MPa"\nmin-fragment-length = "3 cm"\n'
                      'sample-interval = "50 us"\nduration = "1 ms"\n')
    out = tmp_path / "run"
    summary = run_json("run", "--config", config, "--output", out, "--movie")
    assert summary["n_fragments"] == 2 and summary["sigma_c_pa"] == pytest.approx(1.9e7)
    assert summary["mode"] == "predict"
    names = {Path(f).name for f in summary["files"]}
    assert {"summary.json", "trajectory.h5", "cascade.vtkhdf", "cascade.mp4", "cascade.gif"} <= names
    from rodbreak.output import io

    trajectory = io.load_trajectory(out / "trajectory.h5")
    assert trajectory.n_fragments == 2 and trajectory.positions.shape[0] == len(trajectory.times)
    assert json.loads((out / "summary.json").read_text())["n_fragments"] == 2
    # flags win over the config file
    again = run_json("run", "--config", config, "--twist", "0deg")
    assert again["n_fragments"] > 2


def test_shape_json_and_figure(run_json, tmp_path):
    shape = run_json("shape", "--end-distance", "18cm", "--twist", "0deg", "--figure", tmp_path / "shape.png")
    for key in ("kappa_max_per_m", "end_distance_m", "twist_rad", "energy_j", "end_force_n"):
        assert key in shape
    from rodbreak.solvers.planar_elastica import solve_end_distance

    elastica = solve_end_distance(0.18, 0.24)
    # the README: kappa_max within 0.04 % of the closed-form elastica at 50 elements (2.2e-4
    # there; 3.6e-5 on the default, finer mesh)
    assert shape["kappa_max_per_m"] == pytest.approx(elastica.kappa_max, rel=4e-4)
    coarse = run_json("shape", "--end-distance", "18cm", "--twist", "0deg", "--elements", "50")
    assert coarse["n_elements"] == 50
    assert coarse["kappa_max_per_m"] == pytest.approx(elastica.kappa_max, rel=4e-4)
    assert (tmp_path / "shape.png").stat().st_size > 10_000


def test_sweep_resumes_and_phase_diagram_and_quench(run_json, tmp_path):
    config = tmp_path / "sweep.toml"
    # the machinery (resume, tables, figures) with the paper's model and mesh: fast; the converged
    # model's physics is tested in test_cascade and test_experiments
    config.write_text('protocol = "twist"\n[grid]\ntwist = "0deg:300deg:3"\nend_distance = ["19cm", "22.5cm"]\n'
                      '[fixed]\nmin_fragment_length = "3cm"\nfracture_model = "paper"\n')
    first = run_json("sweep", config, "--out", tmp_path / "sweep", "--workers", "1")   # pools: test_sweep
    assert first["points"] == 6 and first["errors"] == 0
    stamp = (tmp_path / "sweep" / "results.csv").read_text()
    second = run_json("sweep", config, "--out", tmp_path / "sweep", "--workers", "1")
    assert second == first and (tmp_path / "sweep" / "results.csv").read_text().count("\n") == stamp.count("\n")
    phase = run_json("phase-diagram", "--out", tmp_path / "pd", "--twist", "0deg,320deg",
                     "--end-distance", "19cm,23cm", "--workers", "1", "--fracture-model", "paper")
    assert phase["points"] == 4 and 1.3 < phase["C"] < 1.7
    assert (tmp_path / "pd" / "phase_diagram.png").exists() and (tmp_path / "pd" / "phase_diagram.pdf").exists()
    quench = run_json("quench", "--out", tmp_path / "q", "--speeds", "1mm/s,30mm/s,0.5m/s",
                      "--samples", "1", "--workers", "1", "--fracture-model", "paper")
    assert quench["length_exponent"] == pytest.approx(-0.25, abs=0.05)
    assert quench["number_exponent"] > 0


def test_calibrate_bench_files(run_json, tmp_path):
    out = run_json("calibrate", "--calipers", DATA / "calipers.csv", "--buckling", DATA / "buckling.csv",
                   "--weighing", DATA / "weighing.csv", "--pendulum", DATA / "pendulum.csv",
                   "--inertia", "2e-6 kg*m^2", "--trials", DATA / "trials.csv", "--output", tmp_path)
    constants = out["constants"]
    assert constants["youngs_modulus"]["value"] == pytest.approx(3.8e9, rel=0.1)
    assert 0 < constants["poisson_ratio"]["stderr"] < 0.2
    assert len(out["trials"]) == 13 and all(t["kappa_c_per_m"] > 0 for t in out["trials"])
    assert (tmp_path / "trials_kappa.csv").exists() and (tmp_path / "constants.csv").exists()


@pytest.mark.slow
def test_reproduce_quick(run_json, tmp_path):
    # in-process: no 900 s subprocess timeout any more (pytest-timeout is not a dependency)
    report = run_json("reproduce", "--out", tmp_path)
    assert report["phase_diagram"]["theory_agreement"] > 0.9
    assert [c["n_fragments"] > 2 for c in report["cascades"]] == [True, False]
    assert report["paper_model"]["phase_diagram"]["fracture_model"] == "paper"
    for name in ("phase_diagram/phase_diagram.png", "quench/quench_scaling.pdf",
                 "cascades/cascade_0deg.mp4", "cascades/cascade_300deg.gif", "report.json",
                 "paper_model/phase_diagram/phase_diagram.png"):
        assert (tmp_path / name).exists(), name


BAD = [
    (["run", "--end-distance", "30cm"], "--end-distance must be in (0, L = 0.24 m)"),
    (["run", "--end-distance", "18kg"], "--end-distance must be a length"),
    (["run", "--twist", "abc"], "--twist must be an angle"),
    (["run", "--twist", "400deg", "--critical-stress", "19MPa"], "twist must be in"),
    (["run", "--end-distance", "18cm", "--poisson-ratio", "0.7"], "--poisson-ratio must be in (-1, 0.5]"),
    (["run", "--end-distance", "18cm", "--radius", "-1mm"], "radius"),
    (["run", "--end-distance", "18cm", "--min-fragment-length", "30cm"],
     "--min-fragment-length must be in [0, length = 0.24 m)"),
    (["run", "--end-distance", "18cm", "--criterion", "tresca"], "criterion"),
    (["run", "--end-distance", "18cm", "--dt", "1ms"], "dt must be <="),
    (["run", "--end-distance", "18cm", "--material", "glass"], "material must be one of"),
    (["run", "--config", "missing.toml"], "config file not found"),
    (["shape", "--twist", "10deg"], "--end-distance is required"),
    (["quench", "--out", "q", "--speeds", "1mm/s,2mm/s"], "at least 3"),
    (["calibrate", "--pendulum", str(DATA / "pendulum.csv")], "--inertia is required"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_bad_input_is_one_line_and_exit_code_2(rodbreak, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)  # relative paths ('q', 'missing.toml') as from a shell there
    out = rodbreak(*args)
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
def test_bad_config_is_one_line_and_exit_code_2(rodbreak, tmp_path, monkeypatch, content, message):
    path = tmp_path / "c.toml"
    path.write_text(content)
    monkeypatch.chdir(tmp_path)
    out = rodbreak("run", "--config", path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines


def test_unknown_option_is_a_usage_error_and_verbose_shows_details(rodbreak):
    out = rodbreak("run", "--bogus", "1")
    assert out.returncode == 2 and "No such option" in out.stderr
    verbose = rodbreak("--verbose", "run", "--end-distance", "30cm")
    assert verbose.returncode == 2 and "Traceback" in verbose.stderr
    assert verbose.stderr.strip().splitlines()[-1].startswith("rodbreak: error:")


@pytest.mark.slow  # a subprocess (3 s); the commands are tested in-process
# The one test that starts a real interpreter. It is kept because only a separate process shows
# what in-process calls cannot: that `python -m rodbreak` (__main__.py's sys.exit(main())) hands
# the exit code to the shell, and that stderr is one line with a bare interpreter's own warning
# filters, logging set-up and start-up (no pytest capture in between). One cheap error case.
def test_python_dash_m_reaches_the_shell(tmp_path):
    out = subprocess.run([sys.executable, "-m", "rodbreak", "run", "--twist", "abc"], capture_output=True,
                         text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rodbreak: error:") and "--twist must be an angle" in lines[0]
