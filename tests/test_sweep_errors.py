"""`rodbreak sweep` when something is wrong: a bad config, failed points, a bad scheduler, Ctrl-C.

The contract: bad input prints one line `rodbreak: error: ...` on stderr and exits with code 2
before any work (no output folder); failed points exit with code 1 and a one-line summary (the
table written, `--retry-errors` reruns just them); Ctrl-C exits with code 130 and says how to
resume. Calls go through `rodbreak.cli.main(argv)` in this process (capfd sees what a shell
would), except the Ctrl-C test, which signals a real `python -m rodbreak sweep`.
"""

import json
import re
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

import rodbreak.experiments.protocols
from rodbreak import cli
from rodbreak.studies import sweep
from rodbreak.errors import ParameterError

#: a fast point: the paper's instantaneous model on the paper's 50 elements (about 20 ms)
FAST = '[fixed]\nfracture_model = "paper"\nn_elements = 50\n'


def rodbreak_cli(capfd, *args):
    """(exit code, stdout, stderr lines) of one in-process `rodbreak` call."""
    capfd.readouterr()
    code = cli.main([str(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err.splitlines()


def records(out):
    """The finished points' record files in a sweep folder (not the temporary files of a write)."""
    return [p for p in (out / "results").glob("*.json") if not p.name.startswith(".")]


def write_config(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def assert_one_error_line(code, err, *fragments):
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("rodbreak: error: "), err
    for fragment in fragments:
        assert fragment in err[0], err[0]


# --- bad configs: one line, exit code 2, nothing written ------------------------------------

GRID = '[grid]\nend_distance = ["19cm", "22cm"]\n'


@pytest.mark.parametrize("text, fragments", [
    ("samples = 0\n" + GRID + FAST, ["samples must be an integer >= 1, got 0"]),
    ("samples = -3\n" + GRID + FAST, ["samples must be an integer >= 1, got -3"]),
    ("samples = 2.7\n" + GRID + FAST, ["samples must be an integer >= 1, got 2.7"]),
    ('samples = "many"\n' + GRID + FAST, ["samples must be an integer >= 1, got 'many'"]),
    ("samples = 2\nseed = -1\n" + GRID + FAST, ["seed must be an integer >= 0, got -1"]),
    ("grid = 5\n", ["grid must be a table", "got grid = 5"]),
    ('fixed = ["paper"]\n' + GRID, ["fixed must be a table"]),
    ('protocol = "bogus"\n' + GRID, ["protocol must be one of 'twist', 'quench', 'impact', got 'bogus'"]),
    (GRID + FAST + 'radius = "13cm"\n', ["point 0 (end_distance=0.19)", "radius must be < length / 2 = 0.12 m"]),
    ('protocol = "quench"\n[grid]\ntwist = ["0deg", "90deg"]\n' + FAST, ["protocol 'quench' needs a speed"]),
    ('[grid]\nend_distance = ["19cm", "30cm"]\n' + FAST, ["point 1 (end_distance=0.3)", "end_distance must be in (0, L"]),
    ('[grid]\nend_distance = ["19cm"]\n[fixed]\nend_distance = "20cm"\n', ["end_distance in both [grid] and [fixed]"]),
    ('[grid]\nend_distance = ["19cm"]\n[fixed]\nbogus = 1\n', ["unknown setting 'bogus'"]),
], ids=["samples-0", "samples-negative", "samples-float", "samples-text", "seed-negative", "grid-not-a-table",
        "fixed-not-a-table", "unknown-protocol", "radius-13cm", "quench-without-speed", "end-distance-above-L",
        "grid-and-fixed", "unknown-setting"])
def test_bad_config_is_one_line_and_exit_2_before_any_work(capfd, tmp_path, text, fragments):
    config = write_config(tmp_path, text)
    code, out, err = rodbreak_cli(capfd, "sweep", config, "--out", tmp_path / "out", "--workers", "1")
    assert_one_error_line(code, err, "sweep config: ", *fragments)
    assert out == "" and not (tmp_path / "out").exists()


@pytest.mark.parametrize("point, fragment", [
    ({"protocol": "quench"}, "needs a speed"),
    ({"protocol": "twist", "end_distance": 0.19, "sigma_c": 1e7}, "not both"),
    ({"protocol": "twist", "end_distance": 0.19, "freeze_fragments": 1}, "freeze_fragments must be true or false"),
    ({"protocol": "twist", "end_distance": 0.19, "bogus": 1}, "unknown settings ['bogus']"),
    ({"protocol": "shear"}, "protocol must be one of 'twist', 'quench', 'impact'"),
])
def test_run_point_refuses_what_validate_point_refuses_alike(point, fragment):
    with pytest.raises(ParameterError, match=re.escape(fragment)) as checked:
        rodbreak.experiments.protocols.validate_point(point)
    with pytest.raises(ParameterError) as ran:      # before any statics: one parser for both
        rodbreak.experiments.protocols.run_point(point)
    assert str(ran.value) == str(checked.value)


def test_a_billion_point_grid_is_refused_before_it_is_built(capfd, tmp_path):
    config = write_config(tmp_path, '[grid]\ntwist = "0deg:300deg:1000"\nend_distance = "16cm:23cm:1000"\n'
                                    'speed = "1mm/s:1m/s:1000"\n' + FAST)
    start = time.monotonic()
    code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", tmp_path / "out")
    assert time.monotonic() - start < 5
    assert_one_error_line(code, err, "1,000,000,000 points (1000 twist x 1000 end_distance x 1000 speed)",
                          "limit of 1,000,000 points", "split it into several sweeps")
    assert not (tmp_path / "out").exists()
    samples = write_config(tmp_path, "samples = 5000000\n" + FAST, "samples.toml")
    code, _, err = rodbreak_cli(capfd, "sweep", samples, "--out", tmp_path / "out")
    assert_one_error_line(code, err, "5,000,000 points", "limit of 1,000,000")
    with pytest.raises(ParameterError, match="limit of 1,000,000"):      # the library refuses too
        sweep.grid_points(x=range(1001), y=range(1001))
    with pytest.raises(ParameterError, match="limit of 1,000,000"):
        sweep.ensemble_points([{"x": 1}, {"x": 2}], 600_000, seed=1)


def test_phase_diagram_and_quench_samples_are_checked(capfd, tmp_path):
    for command in ("phase-diagram", "quench"):
        for samples, fragment in (("0", "--samples must be an integer >= 1, got 0"),
                                  ("2000000", "--samples must be at most 1,000,000")):
            code, _, err = rodbreak_cli(capfd, command, "--out", tmp_path / command, "--samples", samples)
            assert_one_error_line(code, err, fragment)
            assert not (tmp_path / command).exists()


# --- scheduler ------------------------------------------------------------------------------

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address, fragment", [
    ("junk://x", "scheduler must be a Dask address like 'tcp://host:8786'"),
    ("tcp://host-without-port", "scheduler must be a Dask address"),
    (f"tcp://127.0.0.1:{free_port()}", "cannot reach the Dask scheduler at tcp://127.0.0.1:"),
])
def test_bad_scheduler_is_one_line_at_once(capfd, tmp_path, address, fragment):
    config = write_config(tmp_path, GRID + FAST)
    start = time.monotonic()
    code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", tmp_path / "out", "--scheduler", address)
    assert time.monotonic() - start < 5
    assert_one_error_line(code, err, fragment)
    assert not (tmp_path / "out").exists()


# --- failed points: exit code 1, a summary line, --retry-errors -----------------------------

@pytest.fixture
def flaky_run_point(monkeypatch):
    """run_point, but RuntimeError at end_distance 19 cm while calls['fail']; counts calls per end distance."""
    real = rodbreak.experiments.protocols.run_point
    calls = {"fail": True}

    def flaky(params):
        d = round(params["end_distance"], 6)
        calls[d] = calls.get(d, 0) + 1
        if calls["fail"] and d == 0.19:
            raise RuntimeError("the solver had a bad day")
        return real(params)

    monkeypatch.setattr(rodbreak.experiments.protocols, "run_point", flaky)
    sweep.load_task.cache_clear()                 # resolve "rodbreak.experiments.protocols:run_point" again
    yield calls
    sweep.load_task.cache_clear()


def test_failed_points_exit_1_with_a_summary_and_retry_errors_reruns_only_them(capfd, tmp_path, flaky_run_point):
    calls = flaky_run_point
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm", "20cm", "21cm"]\n' + FAST)
    out = tmp_path / "out"
    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json")
    assert code == 1
    assert err == [f"rodbreak: 1 of 3 points failed (first: RuntimeError: the solver had a bad day); "
                   f"rerun with --retry-errors to run them again (table: {out / 'results.csv'})"]
    assert json.loads(stdout)["errors"] == 1
    table = pd.read_csv(out / "results.csv")                        # the table is still written
    assert list(table["status"]) == ["error", "ok", "ok"]
    stamps = {p.name: p.stat().st_mtime_ns for p in records(out)}

    code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json")
    assert code == 1 and len(err) == 1 and calls[0.19] == 1       # a plain rerun keeps the error

    calls["fail"] = False
    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json",
                                     "--retry-errors")
    assert code == 0 and err == [] and json.loads(stdout)["errors"] == 0
    assert calls == {"fail": False, 0.19: 2, 0.2: 1, 0.21: 1}      # only the failed point ran again
    table = pd.read_csv(out / "results.csv")
    assert list(table["status"]) == ["ok"] * 3
    failed_key = table["key"][0]
    assert {p.name: p.stat().st_mtime_ns for p in records(out)
            if p.stem != failed_key} == {n: t for n, t in stamps.items() if n != f"{failed_key}.json"}


# --- Ctrl-C ---------------------------------------------------------------------------------

def test_ctrl_c_in_any_command_is_exit_130_and_one_line(capfd, monkeypatch):
    def interrupted(settings, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.experiment, "run_experiment", interrupted)
    code, out, err = rodbreak_cli(capfd, "run", "--end-distance", "18cm")
    assert code == 130 and out == ""
    assert err == ["rodbreak: interrupted; nothing was saved"]  # a run keeps nothing it had not finished


@pytest.mark.slow  # a subprocess sweep; test_sweep's Ctrl-C and SIGKILL tests cover stopping and resuming in the default set
def test_sigint_stops_a_sweep_with_exit_130_and_a_rerun_completes_it(capfd, tmp_path):
    n = 120
    config = write_config(tmp_path, f'[grid]\nend_distance = "17cm:23cm:{n}"\n' + FAST)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "rodbreak", "sweep", str(config), "--out", str(out),
                             "--workers", "2", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            # a shell's background job ignores SIGINT, and children inherit that
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while len(records(out)) < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no results after 60 s"
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=20)
    assert proc.returncode == 130, stderr
    saved = len(records(out))
    assert 3 <= saved < n and stdout == ""
    assert stderr.splitlines() == [f"rodbreak: interrupted; {saved} of {n} points are saved in {out}: "
                                   "rerun the same command to resume"]
    assert set(pd.read_csv(out / "results.csv")["status"]) == {"ok", "pending"}
    stamps = {p.name: p.stat().st_mtime_ns for p in records(out)}

    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json")
    assert code == 0 and err == []
    assert json.loads(stdout)["ok"] == n
    assert all((out / "results" / name).stat().st_mtime_ns == t for name, t in stamps.items())  # kept
    assert (pd.read_csv(out / "results.csv")["status"] == "ok").all()
