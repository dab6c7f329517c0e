"""What the sweeps and the studies (sweep, phase-diagram, quench, reproduce) check before any point
runs: each point's seed, the units of a distribution's parameters and its range, every point's
settings, settings given twice, the options of the studies, the sweep's record, an empty --out;
and the line a sweep stopped by SIGTERM prints.

Refusals are one line naming the option or config entry, exit code 2, and nothing written: no
output folder, or the folder as it was. Calls go through `rodbreak.cli.main(argv)` in this process.
"""

import json
import os
import signal

import pandas as pd
import pytest

import rodbreak.experiments.protocols
import sweep_tasks  # noqa: F401  (tasks the sweeps here run, importable by name)
from rodbreak.studies import reproduce, sweep
from rodbreak.errors import ParameterError
from rodbreak.studies.sweep import store
from rodbreak.studies.sweep.config import TAIL, sweep_points
from rodbreak.model.units import UserError
from test_sweep_errors import FAST, assert_one_error_line, records, rodbreak_cli, write_config


def refused(capfd, tmp_path, *args, out_name="out"):
    """The one error line of a rodbreak call that must be refused (exit code 2) before any output."""
    code, out, err = rodbreak_cli(capfd, *args)
    assert code == 2 and out == "" and len(err) == 1 and err[0].startswith("rodbreak: error: "), (code, out, err)
    assert not (tmp_path / out_name).exists()
    return err[0]


def sweep_refused(capfd, tmp_path, text):
    """The one error line of `rodbreak sweep` on a config of text; no output folder made."""
    return refused(capfd, tmp_path, "sweep", write_config(tmp_path, text), "--out", tmp_path / "out",
                   "--workers", "1")


# --- 1. every point's seed ------------------------------------------------------------------

DISORDER = 'seed = 1\nsamples = 1\n[grid]\nend_distance = ["19cm", "20cm"]\n' + FAST + "strength_disorder = 0.05\n"


def test_every_point_has_a_seed_from_the_config_seed_and_its_index():
    config = {"seed": 1, "samples": 1, "grid": {"end_distance": ["19cm", "20cm"]},
              "fixed": {"strength_disorder": 0.05}}
    points = sweep_points(config)
    seeds = [p["seed"] for p in points]
    assert len(set(seeds)) == 2 and all(isinstance(s, int) and 0 <= s < 2 ** 63 for s in seeds)
    assert [p["seed"] for p in sweep_points(config)] == seeds                   # the same on every call
    assert [p["seed"] for p in sweep_points({**config, "seed": 2})] != seeds   # from the config's seed
    assert "sample" not in points[0]                                           # one sample: no label
    one = sweep_points({**config, "grid": {"end_distance": ["19cm"]}})
    assert one[0]["seed"] == seeds[0]                                          # by the point's index
    impact = sweep_points({"protocol": "impact", "seed": 1, "fixed": {"speed": "30 m/s"}})
    assert impact[0]["seed"] == seeds[0]                                       # every protocol alike


def test_a_sweep_with_disorder_gives_the_same_fragments_every_run_and_records_the_seed(capfd, tmp_path):
    config = write_config(tmp_path, DISORDER)
    tables = []
    for name in ("a", "b"):
        code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", tmp_path / name, "--workers", "1", "--json")
        assert code == 0, err
        tables.append(pd.read_csv(tmp_path / name / "results.csv"))
    a, b = tables
    assert list(a["seed"]) == [p["seed"] for p in sweep_points(
        {"seed": 1, "grid": {"end_distance": ["19cm", "20cm"]}, "fixed": {"strength_disorder": 0.05}})]
    assert list(a["fragment_lengths_m"]) == list(b["fragment_lengths_m"]) and list(a["seed"]) == list(b["seed"])


# --- 2. the units of a distribution's parameters ----------------------------------------------

def test_a_weibull_modulus_with_a_unit_is_refused_and_the_scale_keeps_its_unit(capfd, tmp_path):
    line = sweep_refused(capfd, tmp_path, 'samples = 2\n[distributions]\ncritical_stress = ["weibull", "19 MPa", '
                                          '"6 MPa"]\n' + FAST + 'end_distance = "19cm"\n')
    assert "[distributions] critical_stress: the weibull modulus (a plain number)" in line and "'6 MPa'" in line
    points = sweep_points({"samples": 200, "seed": 4, "fixed": {"end_distance": "19cm"},
                           "distributions": {"critical_stress": ["weibull", "19 MPa", 6]}})
    median = pd.Series([p["critical_stress"] for p in points]).median()
    assert 15e6 < median < 21e6                   # scale 19 MPa, modulus 6: median 19 MPa * ln(2)^(1/6)


@pytest.mark.parametrize("spec, fragment", [
    ('["lognormal", "19 MPa", "1 MPa"]', "the lognormal sigma (a plain number)"),
    ('["normal", "19 MPa", "2 cm"]', "the normal sd must be a stress"),
    ('["uniform", "1 cm", "20 MPa"]', "the uniform low must be a stress"),
    ('["normal", "19 MPa"]', "a normal distribution takes 2 value(s), ['normal', mean, sd]"),
    ('["cauchy", "19 MPa", "1 MPa"]', "must be a list, one of ['normal', mean, sd]"),
    ('"19 MPa"', "must be a list, one of"),
    ('["normal", "19 MPa", "-1 MPa"]', "must be ('normal', mean, sd) with sd >= 0"),
    ('["weibull", "19 MPa", -2]', "with scale > 0, modulus > 0"),
])
def test_each_distribution_parameter_has_its_kind(capfd, tmp_path, spec, fragment):
    line = sweep_refused(capfd, tmp_path, f"samples = 2\n[distributions]\ncritical_stress = {spec}\n" + FAST)
    assert "sweep config: [distributions] critical_stress" in line and fragment in line, line


def test_a_setting_that_is_no_quantity_can_only_be_fixed(capfd, tmp_path):
    line = sweep_refused(capfd, tmp_path, 'samples = 2\n[distributions]\nn_elements = ["normal", 50, 5]\n'
                                          '[fixed]\nend_distance = "19cm"\n')
    assert "n_elements is not a quantity, so it can only be ['fixed', value]" in line
    fixed = sweep_points({"samples": 2, "fixed": {"end_distance": "19cm"},
                          "distributions": {"n_elements": ["fixed", 50]}})
    assert [p["n_elements"] for p in fixed] == [50, 50]


# --- 3. every point's settings, and each distribution's range ---------------------------------

@pytest.mark.parametrize("text, fragments", [
    ('samples = 3\n[distributions]\ncritical_stress = ["normal", "19 MPa", "10 MPa"]\n[fixed]\nend_distance = "19cm"\n',
     ["[distributions] critical_stress = ['normal', '19 MPa', '10 MPa'] can draw critical_stress = -3.1e+07 Pa",
      "its low end", "critical_stress must be > 0", "lognormal or weibull"]),
    ('samples = 3\n[distributions]\nweibull_modulus = ["normal", 3, 2]\n[fixed]\nend_distance = "19cm"\n',
     ["weibull_modulus = ['normal', 3, 2] can draw weibull_modulus = -7", "weibull_modulus"]),
    ('samples = 3\n[distributions]\nend_distance = ["uniform", "18cm", "30cm"]\n',
     ["can draw end_distance = 0.3 m (its high end", "end_distance must be in (0, L"]),
    ('[fixed]\nweibull_modulus = -2\nend_distance = "19cm"\n', ["point 0", "weibull_modulus"]),
    ('[fixed]\nweibull_modulus = 6\nstrength_disorder = 0.05\nend_distance = "19cm"\n',
     ["point 0", "give strength_disorder or weibull_modulus, not both"]),
    ('[fixed]\nstrength_disorder = 0.5\nend_distance = "19cm"\n',
     ["point 0", "strength_disorder (--strength-disorder) must be in [0, 0.3]"]),
    ('[fixed]\nweibull_modulus = 0.01\nend_distance = "19cm"\n', ["point 0", "weibull_modulus", "[1, 200]"]),
    ('protocol = "impact"\n[grid]\nspeed = ["30 m/s", "500 m/s"]\n',
     ["point 1 (speed=500)", "speed must be in (0, ", "axial wave speed"]),
    ('protocol = "quench"\n[fixed]\nspeed = "3 mm/s"\nmin_fragment_length = "3cm"\nlambda0 = "1cm"\n',
     ["point 0", "give min_fragment_length (a fixed lambda) or lambda0 and v0"]),
])
def test_values_that_would_fail_only_at_run_time_are_refused_before_any_point(capfd, tmp_path, text, fragments):
    line = sweep_refused(capfd, tmp_path, text)
    assert line.startswith("rodbreak: error: sweep config: ")
    for fragment in fragments:
        assert fragment in line, line


def test_the_range_checked_is_the_stated_tail_of_each_distribution():
    from scipy import stats

    from rodbreak.studies.sweep.config import distribution_range

    assert TAIL == pytest.approx(stats.norm.sf(5), rel=1e-12)
    assert distribution_range(("normal", 19e6, 1e6)) == pytest.approx((14e6, 24e6))       # mean +- 5 sd
    assert distribution_range(("uniform", 1.0, 2.0)) == (1.0, 2.0)
    low, high = distribution_range(("weibull", 19e6, 6.0))
    assert stats.weibull_min(6.0, scale=19e6).cdf(low) == pytest.approx(TAIL)
    # a normal whose 5 sd stay valid is accepted (the README's example), and its draws are checked one by one
    readme = {"samples": 5, "seed": 1, "grid": {"twist": "0deg:300deg:6"},
              "fixed": {"min_fragment_length": "3 cm", "strength_disorder": 0.02},
              "distributions": {"sigma_c": ["normal", "19 MPa", "1 MPa"], "radius": ["normal", "0.7 mm", "0.03 mm"]}}
    assert len(sweep_points(readme)) == 30
    weak = r"sweep config: point 2 \(radius=0.000721587, sigma_c=1.86691e\+07, sample=2\): twist must be"
    with pytest.raises(UserError, match=weak):
        sweep_points({**readme, "grid": {"twist": ["355deg"]}})      # a draw too weak for 355 deg of twist


def test_a_decimal_comma_in_any_section_is_refused_before_any_point(capfd, tmp_path):
    for text in ('[fixed]\nsigma_c = "19,5 MPa"\n', '[grid]\nsigma_c = "19,5 MPa"\n[fixed]\n',
                 'samples = 2\n[distributions]\nsigma_c = ["normal", "19,5 MPa", "1 MPa"]\n[fixed]\n'):
        line = sweep_refused(capfd, tmp_path, text + FAST[8:])
        assert "sigma_c" in line and "19,5 MPa" in line, line


# --- 5. one setting under two names ----------------------------------------------------------

def test_critical_stress_and_sigma_c_together_are_refused(capfd, tmp_path):
    line = sweep_refused(capfd, tmp_path, '[fixed]\ncritical_stress = "19 MPa"\nsigma_c = "20 MPa"\n' + FAST[8:])
    assert "critical_stress (in [fixed]) and sigma_c (in [fixed]) are one setting under 2 names" in line
    line = sweep_refused(capfd, tmp_path, '[grid]\nsigma_c = ["19 MPa", "20 MPa"]\n[fixed]\n'
                                          'critical_stress = "19 MPa"\n' + FAST[8:])
    assert "critical_stress (in [fixed]) and sigma_c (in [grid])" in line
    line = sweep_refused(capfd, tmp_path, '[grid]\nsigma_c = ["19 MPa"]\n[fixed]\nsigma_c = "19 MPa"\n')
    assert "sigma_c in both [grid] and [fixed]" in line
    with pytest.raises(ParameterError, match="critical_stress and sigma_c are the same setting"):
        rodbreak.experiments.protocols.validate_point({"critical_stress": 1.9e7, "sigma_c": 2e7})


# --- 4. the studies' options, checked up front -----------------------------------------------

@pytest.mark.parametrize("args, fragments", [
    (["quench", "--speeds", "0mm/s,1mm/s,2mm/s"], ["--speeds: speed must be > 0 m/s, got 0"]),
    (["quench", "--speeds", "1mm/s,1mm/s,2mm/s"], ["--speeds must hold at least 3 different speeds", "got 2"]),
    (["quench", "--strength-disorder", "-1"], ["--strength-disorder must be in [0, 0.3]", "got -1"]),
    (["quench", "--fracture-model", "bogus"], ["--fracture-model must be 'dynamic' or 'paper', got 'bogus'"]),
    (["quench", "--seed", "-1"], ["--seed must be an integer >= 0, got -1"]),
    (["phase-diagram", "--strength-disorder", "-1"], ["--strength-disorder must be in [0, 0.3]", "got -1"]),
    (["phase-diagram", "--end-distance", "30cm,40cm"], ["--end-distance: end_distance must be in (0, L = 0.24 m)"]),
    (["phase-diagram", "--twist", "0deg,3000deg"], ["--twist"]),
    (["phase-diagram", "--twist", ","], ["--twist must hold at least one value, got none"]),
    (["quench", "--speeds", ""], ["--speeds must hold at least one value, got none"]),
    (["phase-diagram", "--min-fragment-length", "30cm"], ["--min-fragment-length"]),
    (["phase-diagram", "--material", "bogus"], ["--material: material must be one of ['spaghetti']"]),
    (["phase-diagram", "--workers", "0"], ["--workers must be an integer >= 1"]),
    (["reproduce", "--workers", "0"], ["--workers must be an integer >= 1"]),
    (["reproduce", "--scheduler", "junk://x"], ["scheduler must be a Dask address like 'tcp://host:8786'"]),
])
def test_studies_refuse_bad_options_before_any_folder_or_output(capfd, tmp_path, args, fragments):
    line = refused(capfd, tmp_path, *args, "--out", tmp_path / "out")
    for fragment in fragments:
        assert fragment in line, line


def test_the_experiments_check_their_points_before_any_runs(tmp_path):
    with pytest.raises(ParameterError, match="strength_disorder must be >= 0, got -1"):
        reproduce.phase_diagram_experiment(tmp_path / "pd", [0.0], [0.19], strength_disorder=-1.0)
    with pytest.raises(ParameterError, match=r"phase diagram: point 1 \(end_distance=0.3\): end_distance must be"):
        reproduce.phase_diagram_experiment(tmp_path / "pd", [0.0], [0.19, 0.3])
    with pytest.raises(ParameterError, match="quench: point 0 .*speed must be > 0"):
        reproduce.quench_experiment(tmp_path / "q", [0.0, 1e-3, 2e-3])
    with pytest.raises(ParameterError, match="workers must be an integer >= 1"):
        reproduce.reproduce(tmp_path / "r", workers=0)
    assert list(tmp_path.iterdir()) == []
    disorder = reproduce.phase_diagram_points([0.0], [0.19], strength_disorder=0.02)
    assert disorder[0]["strength_disorder"] == 0.02 and "seed" in disorder[0]   # disorder is never dropped


# --- 6. the sweep's record ------------------------------------------------------------------

@pytest.mark.parametrize("content", [b'{"format": 1, "task": "rodbreak.experiments.protocols:run_point", "keys": ["ab',
                                     bytes(range(256)), b"[1, 2]", b'{"task": 3}'],
                         ids=["truncated", "binary", "a-list", "no-points"])
def test_an_unreadable_sweep_record_is_one_line_and_left_as_it_is(capfd, tmp_path, content):
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm"]\n' + FAST)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sweep.json").write_bytes(content)
    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1")
    assert_one_error_line(code, err, f"{out / 'sweep.json'} is not a sweep record rodbreak can read",
                          "it is left as it is", "give a fresh output folder (--out)")
    assert stdout == "" and (out / "sweep.json").read_bytes() == content
    assert sorted(p.name for p in out.iterdir()) == ["sweep.json"]               # nothing else written
    with pytest.raises(sweep.SweepError, match="not a sweep record"):
        sweep.collect_results(out)


def test_a_table_without_a_sweep_record_is_never_overwritten(capfd, tmp_path):
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm"]\n' + FAST)
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("my,own\n1,2\n")
    code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1")
    assert_one_error_line(code, err, "has results.csv but no sweep.json", "left as they are", "another out_dir")
    assert (out / "results.csv").read_text() == "my,own\n1,2\n" and sorted(p.name for p in out.iterdir()) == [
        "results.csv"]


# --- 7. an empty --out -----------------------------------------------------------------------

@pytest.mark.parametrize("command", ["sweep", "phase-diagram", "quench", "reproduce"])
@pytest.mark.parametrize("out", ["", "  "])
def test_an_empty_out_is_refused_and_nothing_is_written_here(capfd, tmp_path, monkeypatch, command, out):
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm"]\n' + FAST)
    monkeypatch.chdir(tmp_path)
    args = [command, config] if command == "sweep" else [command]
    line = refused(capfd, tmp_path, *args, "--out", out)
    assert f"--out must name a folder, got {out!r}; give '.' for the current directory" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.toml"]


# --- 9. SIGTERM ------------------------------------------------------------------------------

@pytest.fixture
def terminating_run_point(monkeypatch):
    """run_point, but SIGTERM to this process at its second point (as a batch system's time limit sends it)."""
    calls = []

    def run_point(params):
        calls.append(params)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGTERM)
        return {"n_fragments": 2}

    monkeypatch.setattr(rodbreak.experiments.protocols, "run_point", run_point)
    sweep.load_task.cache_clear()                 # resolve "rodbreak.experiments.protocols:run_point" again
    yield calls
    sweep.load_task.cache_clear()


@pytest.mark.skipif(os.name != "posix", reason="SIGTERM cannot be caught on Windows")
def test_sigterm_on_a_sweep_says_what_is_saved_and_a_rerun_resumes(capfd, tmp_path, terminating_run_point):
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM has a handler in this test process")
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm", "20cm", "21cm"]\n' + FAST)
    out = tmp_path / "out"
    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json")
    assert code == store.SIGTERM_EXIT == 143 and stdout == ""
    assert err == [f"rodbreak: stopped by SIGTERM; 1 of 3 points are saved in {out}: rerun the same command "
                   "to resume"]
    assert len(records(out)) == 1 and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    code, stdout, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1", "--json")
    assert code == 0 and json.loads(stdout)["ok"] == 3 and len(terminating_run_point) == 4   # 1 ran again


def test_ctrl_c_in_a_study_says_what_its_sweep_saved(capfd, tmp_path, monkeypatch):
    def interrupted(folder, *args, **kwargs):
        if kwargs.get("samples") == 2:       # the sweep has begun: one of its two points is saved
            table = sweep.run_sweep("sweep_tasks:square", [{"x": 1}, {"x": 2}], folder / "sweep", workers=1,
                                    progress=False)
            (folder / "sweep" / "results" / f"{table['key'][1]}.json").unlink()
        raise KeyboardInterrupt

    monkeypatch.setattr(reproduce, "phase_diagram_experiment", interrupted)
    code, stdout, err = rodbreak_cli(capfd, "phase-diagram", "--out", tmp_path / "pd", "--workers", "1")
    assert code == 130 and stdout == "" and err == ["rodbreak: interrupted; nothing was saved"]
    code, stdout, err = rodbreak_cli(capfd, "phase-diagram", "--out", tmp_path / "pd", "--workers", "1",
                                     "--samples", "2")
    assert code == 130 and stdout == ""
    assert err == [f"rodbreak: interrupted; 1 of 2 points are saved in {tmp_path / 'pd'}: rerun the same "
                   "command to resume"]


# --- after the points: too few results for the analysis, said in one line ---------------------

@pytest.fixture
def quench_failing_at_1mm_s(monkeypatch):
    """run_point, but a RuntimeError at 1 mm/s and a two-piece rod without C at the other speeds."""
    def run_point(params):
        if params["speed"] == 1e-3:
            raise RuntimeError("no luck at 1 mm/s")
        return {"n_fragments": 2, "fragment_lengths_m": [0.1, 0.14], "C": None}

    monkeypatch.setattr(rodbreak.experiments.protocols, "run_point", run_point)
    sweep.load_task.cache_clear()
    yield
    sweep.load_task.cache_clear()


def test_too_few_results_for_the_fits_is_one_line_with_the_first_error(capfd, tmp_path, quench_failing_at_1mm_s):
    out = tmp_path / "q"
    code, stdout, err = rodbreak_cli(capfd, "quench", "--out", out, "--speeds", "1mm/s,2mm/s,3mm/s",
                                     "--samples", "1", "--workers", "1", "--fracture-model", "paper")
    assert_one_error_line(code, err, "quench: speeds whose rods broke, for the power-law fits: 2 of the 3 needed; "
                          "1 of 3 points failed (first: RuntimeError: no luck at 1 mm/s); the table is in "
                          f"{out / 'sweep' / 'results.csv'}")
    assert len(records(out / "sweep")) == 3                     # the points are kept
    with pytest.raises(ParameterError, match="phase diagram: points with a measured C: 0 of the 1 needed"):
        reproduce.phase_diagram_experiment(tmp_path / "pd", [0.0], [0.19], fracture_model="paper", workers=1,
                                           progress=False)


def test_a_lambda_the_rod_cannot_break_at_is_refused_before_any_point(capfd, tmp_path):
    line = refused(capfd, tmp_path, "quench", "--out", tmp_path / "out", "--speeds", "1um/s,2mm/s,3mm/s")
    assert "--speeds: speed 1e-06 m/s gives a minimum fragment length lambda(v) = 0.222025 m, more than half " \
           "the rod length (L / 2 = 0.12 m)" in line
    for point in ({"min_fragment_length": 0.13, "end_distance": 0.2}, {"protocol": "impact", "speed": 30.0,
                                                                       "min_fragment_length": 0.2}):
        with pytest.raises(ParameterError, match=r"min_fragment_length must be at most L / 2 = 0.12 m"):
            rodbreak.experiments.protocols.validate_point(point)


# --- workers that fit the machine ------------------------------------------------------------

def test_workers_whose_memory_would_not_fit_are_refused_before_any_folder(capfd, tmp_path, monkeypatch):
    from rodbreak.solvers import resources
    from rodbreak.studies.sweep.runner import WORKER_BYTES, workers_that_fit

    monkeypatch.setattr(resources, "machine_memory", lambda: 8.0 * WORKER_BYTES)   # room for 4 workers
    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm"]\n' + FAST)
    line = refused(capfd, tmp_path, "sweep", config, "--out", tmp_path / "out", "--workers", "5")
    assert "--workers: 5 worker processes would need " in line and "use at most 3" in line   # each: process + point
    line = refused(capfd, tmp_path, "quench", "--out", tmp_path / "out", "--workers", "5")
    assert line.startswith("rodbreak: error: --workers: 5 worker processes") and "use at most" in line
    assert workers_that_fit(None) <= 4 and workers_that_fit(1, 100.0 * WORKER_BYTES) == 1   # one runs here
    assert workers_that_fit(None, 3.0 * WORKER_BYTES) == 1                                   # the default fits
    with pytest.raises(ParameterError, match="workers: 5 worker processes"):
        sweep.run_sweep("sweep_tasks:square", [{"x": 1}], tmp_path / "lib", workers=5)
    assert not (tmp_path / "lib").exists()


def test_a_sweep_begun_without_seeds_is_not_resumed_with_them_and_says_why(capfd, tmp_path):
    from rodbreak.studies.sweep.points import point_key

    config = write_config(tmp_path, '[grid]\nend_distance = ["19cm"]\n' + FAST)
    out = tmp_path / "out"
    unseeded = [{k: v for k, v in p.items() if k != "seed"} for p in sweep_points(
        {"grid": {"end_distance": ["19cm"]}, "fixed": {"fracture_model": "paper", "n_elements": 50}})]
    out.mkdir()
    manifest = {"format": 1, "task": "rodbreak.experiments.protocols:run_point", "n_points": 1, "keys": [point_key(unseeded[0])],
                "points": unseeded}
    (out / "sweep.json").write_text(json.dumps(manifest))
    code, _, err = rodbreak_cli(capfd, "sweep", config, "--out", out, "--workers", "1")
    assert_one_error_line(code, err, "holds a sweep whose points have no seed", "run this sweep in another out_dir")
    assert json.loads((out / "sweep.json").read_text()) == manifest
