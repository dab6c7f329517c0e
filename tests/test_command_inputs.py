"""Every option of release, impact, calibrate and converge acts or is refused in one line naming it,
before any work; no silent wrong answer (a release's overshoot, a Weibull fit, fragment counts);
the README's convergence table is what `rodbreak converge` prints."""

import importlib.util
import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rodbreak as rb
from rodbreak.experiments import release as rel
from rodbreak.cli.convergence import LEVEL_COLUMNS, level_cells

from test_cli import rodbreak  # noqa: F401  (the fixture: rodbreak in this process)

ROOT = Path(__file__).resolve().parents[1]


def refused(ran, *names: str) -> str:
    """The one error line of a refused call (exit code 2, no traceback), checked to name each of names."""
    lines = ran.stderr.strip().splitlines()
    assert ran.returncode == 2 and len(lines) == 1 and lines[0].startswith("rodbreak: error: "), ran.stderr
    assert "Traceback" not in ran.stderr and ran.stdout == ""
    for name in names:
        assert name in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module", autouse=True)
def imported():
    """The modules the commands import on first use, imported once so that a refusal's time is its own."""
    import rodbreak.studies.calibrate  # noqa: F401
    import rodbreak.solvers.cascade  # noqa: F401
    import rodbreak.cli.entry  # noqa: F401
    import rodbreak.experiments.convergence  # noqa: F401
    import rodbreak.experiments.impact  # noqa: F401
    import rodbreak.output.plots  # noqa: F401
    import rodbreak.experiments.release  # noqa: F401
    import rodbreak.solvers.statics  # noqa: F401
    import rodbreak.studies.sweep  # noqa: F401


def quick(rodbreak, *args):
    """rodbreak(*args), asserted to come back within a second or two (a refusal before any work)."""
    started = time.monotonic()
    ran = rodbreak(*args)
    assert time.monotonic() - started < 2.0, "refused only after work started"
    return ran


@pytest.fixture
def no_work(monkeypatch):
    """The functions that start a release, an impact, a sweep or a Weibull fit fail the test if called."""
    import rodbreak.experiments.impact
    import rodbreak.experiments.release
    import rodbreak.model.strength
    import rodbreak.studies.sweep

    def started(*args, **kwargs):
        raise AssertionError("the work started before the refusal")

    for owner, name in ((rodbreak.experiments.release.Release, "run"), (rodbreak.experiments.impact.Impact, "run"),
                        (rodbreak.studies.sweep, "run_sweep"), (rodbreak.model.strength, "fit_weibull")):
        monkeypatch.setattr(owner, name, started)


# --- release --------------------------------------------------------------------------------

def test_a_freed_hinged_end_has_no_similarity_overshoot(rodbreak):
    # the elastica's hinged end carries no moment (kappa there ~ 0): kappa / kappa0 was 139
    ran = rodbreak("release", "--end-distance", "18cm", "--mode", "end", "--elements", "40", "--json")
    assert ran.returncode == 0, ran.stderr
    summary = json.loads(ran.stdout)
    assert summary["overshoot"] is None and summary["similarity_error"] is None
    assert "no bending moment" in summary["overshoot_note"] and "uniformly curved" in summary["overshoot_note"]
    assert summary["initial_curvature_per_m"] < 0.1 * 13.77   # kappa at the hinge << kappa_max 13.77 1/m
    # the default sigma_c is the held peak, at the middle, not at the freed end: a second fracture says little
    assert "held peak stress" in summary["sigma_c_note"] and "s = 12 cm" in summary["sigma_c_note"]
    given = json.loads(rodbreak("release", "--end-distance", "18cm", "--mode", "end", "--elements", "40",
                                "--critical-stress", "19MPa", "--json").stdout)
    assert given["sigma_c_note"] is None and given["sigma_c_pa"] == 19e6


def test_the_held_peak_note_only_where_the_rod_is_not_freed_at_its_peak():
    s = np.linspace(0.0, 0.24, 7)
    stress = np.array([0.0, 5.0, 9.0, 10.0, 9.0, 5.0, 0.0])
    assert rel.held_peak_note(stress, s, 3) is None                          # a cut at the peak
    assert rel.held_peak_note(np.full(7, 10.0), s, 5) is None                # an arc: held at its peak everywhere
    assert "s = 12 cm" in rel.held_peak_note(stress, s, 5)                   # freed where it is at half the peak


def test_the_similarity_check_passes_a_uniform_arc_and_the_elastica_middle_only():
    from rodbreak.solvers.statics import loaded_equilibrium

    mat = rb.spaghetti()
    arc = rel.arc(mat, 10.0, 100)
    s, kappa = arc.arc_length, arc.curvature()
    assert rel.held_curvature_spread(kappa, s, 98, 0.036) == pytest.approx(0.0, abs=1e-9)  # clamped end
    assert rel.similarity_note(kappa, s, 50, 0.018) is None
    eq = loaded_equilibrium(mat, 0.18, 0.0, n_elements=100)
    s, kappa = eq.rod.arc_length, eq.rod.curvature()
    middle = int(np.argmin(np.abs(s - 0.12)))
    assert rel.held_curvature_spread(kappa, s, middle, 0.018) < rel.SIMILARITY_UNIFORMITY  # 3 %
    end = rel.held_curvature_spread(kappa, s, eq.rod.n_links - 1, 0.036)
    assert end > 10.0 and "no bending moment" in rel.similarity_note(kappa, s, eq.rod.n_links - 1, 0.036)
    near_end = int(np.argmin(np.abs(s - 0.04)))   # a cut 4 cm from the hinge: 14 % off uniform
    note = rel.similarity_note(kappa, s, near_end, 0.006)
    assert note is not None and "no bending moment" not in note


def test_a_release_without_a_similarity_window_says_why():
    mat = rb.spaghetti()
    result = rel.Release(mat, curvature=10.0, n_elements=40, duration=2e-5).run()
    # 40 elements: 8 edges from the cut are 4.8 cm, past 0.15 of the free 12 cm
    assert math.isnan(result.overshoot) and result.overshoot_note.startswith("no similarity window")


@pytest.mark.parametrize("args, names", [
    (("--end-distance", "18cm", "--elements", "2"), ("--elements", "[4, 20000]")),
    (("--end-distance", "18cm", "--elements", "x"), ("--elements",)),
    ((), ("--end-distance", "--curvature")),
    (("--curvature", "10", "--end-distance", "18cm"), ("--end-distance", "--curvature")),
    (("--curvature", "10", "--mode", "end", "--position", "3cm"), ("--position", "--mode end")),
    (("--curvature", "10", "--twist", "30deg"), ("--twist", "--curvature")),
    (("--curvature", "10", "--mode", "sideways"), ("--mode", "cut, end")),
    (("--curvature", "10", "--position", "30cm"), ("--position", "(0, 24 cm]")),
    (("--curvature", "10", "--critical-stress", "-1MPa"), ("--critical-stress", "> 0")),
    (("--curvature", "-3"), ("--curvature", "> 0")),
    (("--curvature", "10", "--fracture-model", "instant"), ("--fracture-model",)),
    (("--curvature", "10", "--material", "glass"), ("--material",)),
    (("--end-distance", "30cm"), ("--end-distance", "(0, 24 cm)")),
])
def test_release_options_are_refused_in_one_line_naming_them(rodbreak, no_work, args, names):
    refused(quick(rodbreak, "release", *args), *names)


# --- impact ---------------------------------------------------------------------------------

def test_impact_on_a_coarse_mesh_warns_as_run_does(rodbreak):
    from rodbreak.model.fracture import fracture_model
    from rodbreak.experiments.impact import impact_resolution
    from rodbreak.rods.der.resolution import ResolutionWarning

    mat = rb.spaghetti()
    with pytest.warns(ResolutionWarning, match=r"n_elements=50 under-resolves the impact: converged outcomes "
                                               r"need >= 2400"):
        assert impact_resolution(mat, 50.0, 2e-3, 50, None, fracture_model("dynamic"))[0] == 50
    # the paper model: the buckling wavelength's 10 edges (12.4 mm at 100 m/s: 194 elements)
    with pytest.warns(ResolutionWarning, match=">= 194"):
        impact_resolution(mat, 100.0, 2e-3, 150, None, fracture_model("paper"))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", ResolutionWarning)
        impact_resolution(mat, 100.0, 2e-3, 200, None, fracture_model("paper"))   # resolved: silent
        assert impact_resolution(mat, 100.0, 2e-3, "auto", None, fracture_model("paper"))[0] == 194
    ran = rodbreak("impact", "--elements", "50", "--speed", "50m/s", "--fracture-model", "paper",
                   "--duration", "10us", "--json")
    assert ran.returncode == 0 and "rodbreak: warning: n_elements=50 under-resolves the impact" in ran.stderr


@pytest.mark.parametrize("args, names", [
    (("--speed", "30m/s", "--out", "{tmp}/impact"), ("--out", "several speeds")),
    (("--speed", "30m/s", "--workers", "0"), ("--workers",)),
    (("--speed", "30m/s", "--workers", "4"), ("--workers",)),
    (("--speed", "30m/s", "--scheduler", "tcp://localhost:8786"), ("--scheduler",)),
    (("--speed", "30m/s,40m/s", "--out", "{tmp}/impact"), ("--speed", "at least 3 different speeds", "got 2")),
    (("--speed", "30m/s,30m/s,40m/s", "--out", "{tmp}/impact"), ("--speed", "got 2")),
    (("--speed", "30m/s", "--samples", "3", "--out", "{tmp}/impact"), ("--speed", "got 1", "--samples")),
    (("--speed", "30m/s,40m/s,2km/s", "--out", "{tmp}/impact"), ("--speed", "159.2")),
    (("--speed", "30m/s,40m/s,50m/s", "--out", "{tmp}/impact", "--workers", "0"), ("--workers", ">= 1")),
    (("--speed", "30m/s,40m/s,50m/s", "--out", "{tmp}/impact", "--workers", "100000"), ("--workers", "at most")),
    (("--speed", "30m/s,40m/s,50m/s", "--out", " "), ("--out must name a folder",)),
    (("--speed", "30m/s,40m/s,50m/s", "--drive", "sideways", "--out", "{tmp}/impact"), ("--drive", "struck")),
    (("--speed", "30m/s,40m/s,50m/s", "--fracture-model", "x", "--out", "{tmp}/impact"), ("--fracture-model",)),
    (("--min-fragment-length", "30cm",), ("--min-fragment-length", "(0, 24 cm)")),
    (("--imperfection", "-1um",), ("--imperfection", ">= 0")),
    (("--duration", "-1s",), ("--duration", "> 0")),
])
def test_impact_options_are_refused_before_any_run(rodbreak, no_work, tmp_path, args, names):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    refused(quick(rodbreak, "impact", *args), *names)
    assert not (tmp_path / "impact").exists()   # no sweep folder made


def test_an_impact_sweep_with_too_few_breaking_speeds_names_them_and_keeps_the_runs(tmp_path):
    from rodbreak.cli.release_impact import _fragment_length_fit
    from rodbreak.model.units import UserError

    table = pd.DataFrame({"speed_m_s": [1.0, 2.0, 30.0, 40.0], "n_fragments": [1, 1, 5, 7],
                          "mean_fragment_length_m": [0.24, 0.24, 0.05, 0.03]})
    with pytest.raises(UserError, match=r"--speed: the rod broke at 2 of the 4 speeds, the fit needs 3 .*at "
                                        r"1 m/s, 2 m/s\).*results\.csv"):
        _fragment_length_fit(table, [1.0, 2.0, 30.0, 40.0], tmp_path)


# --- calibrate ------------------------------------------------------------------------------

def csv(tmp_path, name: str, text: str) -> Path:
    """A bench CSV file in tmp_path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def test_strengths_without_lengths_have_no_reference_length(rodbreak, tmp_path):
    path = csv(tmp_path, "s.csv", "strength [MPa]\n17\n19\n21\n25\n15\n")
    ran = rodbreak("calibrate", "--strengths", path, "--json")
    assert ran.returncode == 0, ran.stderr
    fit = json.loads(ran.stdout)["weibull"]
    assert fit["reference_length_m"] is None and fit["n"] == 5 and fit["weibull_modulus"] > 1
    text = rodbreak("calibrate", "--strengths", path)
    assert text.returncode == 0 and "the specimens' length" in text.stdout
    # a scale "at" a length needs the specimens' lengths: the same scale at 1 cm, 24 cm and 1 m was reported
    refused(quick(rodbreak, "calibrate", "--strengths", path, "--strength-length", "1cm"),
            "--strength-length", "'length [cm]'")


def test_strengths_with_lengths_take_the_strength_length(rodbreak):
    data = ROOT / "examples" / "data" / "strengths.csv"
    fits = {}
    for length in ("1cm", "24cm"):
        ran = rodbreak("calibrate", "--strengths", data, "--strength-length", length, "--json")
        assert ran.returncode == 0, ran.stderr
        fits[length] = json.loads(ran.stdout)["weibull"]
    assert fits["1cm"]["reference_length_m"] == pytest.approx(0.01)
    m = fits["24cm"]["weibull_modulus"]
    # the size effect: scale(1 cm) = scale(24 cm) (1 / 24)^(-1/m)
    assert fits["1cm"]["weibull_scale_pa"] == pytest.approx(fits["24cm"]["weibull_scale_pa"] * 24 ** (1 / m), rel=1e-4)


@pytest.mark.parametrize("text, names", [
    ("strength [MPa]\n19\n19\n19\n19\n", ("column 'strength'", "4 equal strengths", "not identifiable")),
    ("strength [MPa]\n19\n19.0000001\n19\n19\n", ("column 'strength'", "Weibull modulus above")),
    ("strength [MPa]\n19\n20\n", ("column 'strength'", "at least 3")),
    ("strength [MPa]\n19\n-20\n21\n", ("column 'strength'", "> 0")),
    ("length [cm],strength [MPa]\n6,19\n0,20\n6,21\n", ("column 'length'", "> 0")),
])
def test_strengths_that_cannot_give_a_weibull_fit_are_refused(rodbreak, tmp_path, text, names):
    refused(quick(rodbreak, "calibrate", "--strengths", csv(tmp_path, "s.csv", text)), *names)


@pytest.fixture
def no_statics(monkeypatch):
    """The statics of a trial fails the test if it starts."""
    import rodbreak.studies.calibrate.trials

    def started(*args, **kwargs):
        raise AssertionError("a trial's statics started before the refusal")

    monkeypatch.setattr(rodbreak.studies.calibrate.trials, "loaded_equilibrium", started)


@pytest.mark.parametrize("fragments, shown", [("1e20", "1e+20"), ("2.5", "2.5"), ("0", "0"), ("-3", "-3")])
def test_trial_fragment_counts_are_whole_numbers_in_range(rodbreak, no_statics, tmp_path, fragments, shown):
    path = csv(tmp_path, "t.csv", f"twist [deg],end_distance [cm],fragments\n0,18,3\n0,17,{fragments}\n")
    line = refused(quick(rodbreak, "calibrate", "--trials", path), "column 'fragments'", "data row 2", "10,000")
    assert f"got {shown} in" in line


def test_trials_beyond_the_rod_length_are_refused_before_any_statics(rodbreak, no_statics, tmp_path):
    path = csv(tmp_path, "t.csv", "twist [deg],end_distance [cm],fragments\n0,18,3\n0,30,3\n")
    refused(quick(rodbreak, "calibrate", "--trials", path), "column 'end_distance'", "data row 2", "(0, L = 0.24 m)")
    path = csv(tmp_path, "v.csv", "twist [deg],end_distance [cm],fragments,speed [mm/s]\n0,18,3,-1\n")
    refused(quick(rodbreak, "calibrate", "--trials", path), "column 'speed'", "data row 1")


@pytest.mark.parametrize("args, names", [
    (("--strength-length", "3cm"), ("--strength-length acts only with --strengths",)),
    (("--end-conditions", "fixed-free"), ("--end-conditions acts only with --buckling",)),
    (("--inertia", "2e-6 kg*m^2"), ("--inertia acts only with --pendulum or --decay",)),
    (("--inertia-error", "5e-8 kg*m^2"), ("--inertia-error acts only with --inertia",)),
    (("--decay-length", "20cm"), ("--decay-length acts only with --decay",)),
    (("--buckling", "{tmp}/none.csv"), ("--buckling must be a readable CSV file",)),
    (("--trials", "{tmp}/none.csv"), ("--trials must be a readable CSV file",)),
])
def test_calibrate_options_without_what_they_act_on_are_refused(rodbreak, tmp_path, args, names):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    refused(quick(rodbreak, "calibrate", *args), *names)


def test_bad_end_conditions_are_named(rodbreak, tmp_path):
    path = csv(tmp_path, "b.csv", "length [cm],mass [g]\n10,5\n12,3.4\n")
    refused(quick(rodbreak, "calibrate", "--buckling", path, "--end-conditions", "glued"),
            "--end-conditions must be one of", "'glued'")
    assert rodbreak("calibrate", "--buckling", path, "--end-conditions", "fixed-free").returncode == 0


# --- converge -------------------------------------------------------------------------------

@pytest.fixture
def no_meshes(monkeypatch):
    """converge's ladder fails the test if it starts."""
    from rodbreak.experiments import convergence

    def started(*args, **kwargs):
        raise AssertionError("the meshes ran before the refusal")

    monkeypatch.setattr(convergence, "converge_cascade", started)


@pytest.mark.parametrize("args, names", [
    (("--end-distance", "18cm", "--critical-stress", "19MPa"), ("--end-distance", "--critical-stress", "not both")),
    (("--fracture-model", "paper", "--crack-speed", "400m/s"), ("--crack-speed applies to --fracture-model dynamic",)),
    (("--fracture-model", "paper", "--crack-speed", "400m/s", "--incubation-time", "5us"),
     ("--crack-speed and --incubation-time apply to",)),
])
def test_converge_refuses_what_it_would_ignore(rodbreak, no_meshes, args, names):
    refused(quick(rodbreak, "converge", *args), *names)


@pytest.mark.parametrize("args, names, absent", [
    (("--duration", "1e6s"), ("--duration",), ("--sample-interval",)),
    (("--end-distance", "30cm"), ("--end-distance must be in", "0.24 m"), ("end_distance",)),
    (("--min-fragment-length", "30cm"), ("--min-fragment-length must be in",), ("min_fragment_length",)),
    (("--criterion", "tresca"), ("--criterion must be one of",), ()),
    (("--youngs-modulus", "-1GPa"), ("--youngs-modulus must be > 0",), ("youngs_modulus",)),
])
def test_converge_names_its_own_options(rodbreak, args, names, absent):
    line = refused(quick(rodbreak, "converge", *args), *names)
    assert not any(name in line for name in absent)


def test_converge_refuses_replay_and_predict_from_a_config_too(rodbreak, no_meshes, tmp_path):
    config = csv(tmp_path, "c.toml", 'critical-stress = "19 MPa"\n')
    refused(quick(rodbreak, "converge", "--config", config, "--end-distance", "18cm"), "not both")


# --- the README's convergence table ---------------------------------------------------------

def readme_tables():
    """benchmarks/readme_tables.py as a module."""
    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "benchmarks" / "readme_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_readme_table_rows_are_the_printed_cells():
    tables = readme_tables()
    coarse = {"n_elements": 50, "dt_s": 1e-6, "edges_per_lambda": 6.25, "n_fragments": 6,
              "crack_times_s": [0.0, 1.48e-4], "crack_positions_m": [0.12, 0.06], "kappa_c_per_m": 14.09, "C": 1.5461}
    fine = dict(coarse, n_elements=100, n_fragments=8, same_count=False, max_time_change=None, ok=False)
    lines = tables.table_lines([("paper", {"min_fragment_length_m": 0.03, "levels": [coarse, fine]})])
    assert lines[0] == "| model | " + " | ".join(LEVEL_COLUMNS[:-1]) + " |"
    assert lines[2] == "| paper | 50 (auto) | 1000 | 6.2 | 6 | 0.0 148.0 | 14.09 | 1.546 | - |"
    assert lines[3] == "| paper | 100 | 1000 | 6.2 | 8 | 0.0 148.0 | 14.09 | 1.546 | pieces differ |"
    assert level_cells(dict(fine, same_count=True, max_time_change=0.0704))[7] == "7.0 %"
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    first, last = tables.readme_block(text)   # the markers are in the README, in order
    block = text.splitlines()[first:last + 1]
    assert block[2].strip() == lines[0] and sum(line.strip().startswith("| dynamic |") for line in block) == 4


@pytest.mark.slow
def test_the_readme_convergence_table_is_what_converge_prints():
    tables = readme_tables()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert tables.replaced(text, tables.generated_block()) == text, (
        "README's convergence table is stale: python benchmarks/readme_tables.py --write")


# --- the files of converge --out and calibrate --output -------------------------------------

def test_converge_never_writes_over_a_users_file_and_refuses_before_any_mesh(rodbreak, no_meshes, tmp_path):
    folder = tmp_path / "conv"
    folder.mkdir()
    (folder / "convergence.csv").write_text("my own table\n")
    refused(quick(rodbreak, "converge", "--out", folder), "--out", "convergence.csv", "did not write")
    assert (folder / "convergence.csv").read_text() == "my own table\n"
    afile = tmp_path / "afile"
    afile.write_text("keep me")
    refused(quick(rodbreak, "converge", "--out", afile), "--out", "is a file")
    assert afile.read_text() == "keep me"


def test_calibrate_output_keeps_the_users_files(rodbreak, tmp_path):
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "constants.csv").write_text("mine\n")
    line = refused(quick(rodbreak, "calibrate", "--output", theirs), "--output", "constants.csv", "did not write")
    assert "--force" not in line   # calibrate has no --force: the message offers none
    assert (theirs / "constants.csv").read_text() == "mine\n"
    beside = tmp_path / "beside"
    beside.mkdir()
    (beside / "notes.txt").write_text("notes\n")
    assert rodbreak("calibrate", "--output", beside).returncode == 0
    assert (beside / "notes.txt").read_text() == "notes\n"
    assert (beside / "constants.csv").read_text().startswith("constant,value,stderr,")
    earlier = tmp_path / "earlier"   # an earlier version's folder: no record, rodbreak's header
    earlier.mkdir()
    (earlier / "constants.csv").write_text("constant,value,stderr,relative_error,n,unit\n")
    assert rodbreak("calibrate", "--output", earlier).returncode == 0
    assert "youngs_modulus" in (earlier / "constants.csv").read_text()


def test_calibrate_output_is_checked_before_the_trials_statics(rodbreak, no_statics, tmp_path):
    trials = csv(tmp_path, "t.csv", "twist [deg],end_distance [cm],fragments\n0,18,3\n")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "trials_kappa.csv").write_text("mine\n")
    refused(quick(rodbreak, "calibrate", "--trials", trials, "--output", folder), "--output", "trials_kappa.csv")


# --- every refusal names the option as typed, also for extreme values ---------------------------

@pytest.mark.parametrize("args, names", [
    (("run", "--end-distance", "18cm", "--dt", "1s"), ("--dt must be <=",)),
    (("run", "--end-distance", "18cm", "--dt", "0"), ("--dt must be > 0",)),
    (("run", "--critical-stress", "0Pa"), ("--critical-stress must be > 0",)),
    (("run", "--end-distance", "18cm", "--crack-speed", "0"), ("--crack-speed must be > 0",)),
    (("run", "--end-distance", "18cm", "--min-fragment-length", "50m"), ("--min-fragment-length must be in",)),
    # a subnormal lambda or speed: infinite counts, refused by the plan (was an OverflowError)
    (("run", "--end-distance", "18cm", "--min-fragment-length", "1e-310m"), ("raise --min-fragment-length",)),
    (("converge", "--end-distance", "18cm", "--min-fragment-length", "1e-310m"), ("raise --min-fragment-length",)),
    (("impact", "--speed", "1e-310m/s"), ("raise --speed",)),
    (("impact", "--elements", "1"), ("--elements must be 'auto' or an integer in [2, 20000]",)),
    (("reproduce", "--out", "{file}"), ("--out", "is a file, not a folder")),
    (("reproduce", "--out", "{tmp}/r", "--scheduler", "junk"), ("--scheduler must be a Dask address",)),
    (("quench", "--out", "{tmp}/q", "--scheduler", "tcp://127.0.0.1:1"), ("--scheduler: cannot reach",)),
])
def test_extreme_values_are_refused_naming_the_option(rodbreak, tmp_path, args, names):
    file = tmp_path / "a-file"
    file.write_text("mine\n")
    args = [a.replace("{tmp}", str(tmp_path)).replace("{file}", str(file)) for a in args]
    refused(quick(rodbreak, *args), *names)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"] and file.read_text() == "mine\n"


@pytest.mark.parametrize("name, text, fragment", [
    ("trials", "end_distance [cm],twist [deg],fragments\n18,0,2.5\n", "column 'fragments' must hold whole numbers"),
    ("strengths", "strength [MPa]\n19\n20\n", "must hold at least 3 strengths"),
    ("strengths", "strength [m]\n19\n20\n21\n", "must have units of"),
])
def test_a_bench_files_errors_name_its_option_and_file(rodbreak, tmp_path, name, text, fragment):
    path = tmp_path / f"{name}.csv"
    path.write_text(text)
    refused(quick(rodbreak, "calibrate", f"--{name}", path), f"--{name} {str(path)!r}: ", fragment)
