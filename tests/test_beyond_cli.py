"""`rodbreak release` and `rodbreak impact` end to end, in this process."""

import json

import pytest

from rodbreak.model import theory
import rodbreak as rb


from test_cli import rodbreak as shell  # noqa: E402,F401  (test_cli's fixture: rodbreak in this process)


@pytest.fixture
def rodbreak(shell):
    """rodbreak(*args) -> (exit code, stdout, stderr) of `rodbreak args...` run in this process."""

    def call(*args):
        ran = shell(*args)
        return ran.returncode, ran.stdout, ran.stderr

    return call


def test_release_json_and_figure(rodbreak, tmp_path):
    figure = tmp_path / "release.png"
    code, out, err = rodbreak("release", "--curvature", "10 1/m", "--mode", "end", "--elements", "200",
                              "--figure", figure, "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["overshoot"] == pytest.approx(theory.RELEASE_PEAK_RATIO, abs=0.03)
    assert summary["overshoot_theory"] == pytest.approx(1.428, abs=5e-4)
    t0, t1 = summary["window_s"]
    assert 0 < t0 < summary["overshoot_time_s"] <= t1
    assert figure.stat().st_size > 10_000


def test_release_of_the_cut_elastica_breaks_again_lambda_away(rodbreak):
    code, out, err = rodbreak("release", "--end-distance", "18cm", "--elements", "200",
                              "--min-fragment-length", "3cm", "--json")
    assert code == 0, err
    summary = json.loads(out)
    second = summary["second_fracture"]
    # Audoly and Neukirch's cascade: the overshoot reaches sigma_c (the stress at the first crack)
    # as soon as the front is lambda away from the cut, at the edge of the allowed region
    assert second is not None and second["distance_m"] >= 0.03 - 1e-9
    assert second["distance_m"] < 0.03 + 3 * 0.24 / 200
    assert second["stress_pa"] >= summary["sigma_c_pa"]


def test_impact_one_speed_json(rodbreak):
    code, out, err = rodbreak("impact", "--speed", "100m/s", "--elements", "400", "--min-fragment-length",
                              "4mm", "--duration", "100us", "--fracture-model", "paper", "--json")
    assert code == 0, err
    summary = json.loads(out)
    mat = rb.spaghetti()
    assert summary["impact_stress_pa"] == pytest.approx((mat.youngs_modulus * mat.density) ** 0.5 * 100, rel=1e-12)
    assert summary["n_fragments"] >= 2 and min(summary["fragment_lengths_m"]) >= 0.004 - 1e-9
    assert sum(summary["fragment_lengths_m"]) == pytest.approx(mat.length, rel=1e-9)


@pytest.mark.parametrize("args, message", [
    (("release", "--curvature", "10 1/m", "--end-distance", "18cm"), "give exactly one of --end-distance"),
    (("release", "--curvature", "10 1/m", "--mode", "sideways"), "mode must be one of"),
    (("impact", "--speed", "1km/s"), "speed must be in"),
    (("impact", "--speed", "10m/s,20m/s,40m/s"), "--out must be given"),
    (("impact", "--figure", "x.txt"), "--figure must end in"),
])
def test_bad_input_is_one_line_and_exit_code_2(rodbreak, args, message):
    code, out, err = rodbreak(*args)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_impact_sweep_fits_the_fragment_length_exponent_and_resumes(rodbreak, tmp_path):
    args = ("impact", "--speed", "70m/s,85m/s,100m/s", "--samples", "2", "--elements", "200",
            "--min-fragment-length", "6mm", "--duration", "150us", "--fracture-model", "paper",
            "--workers", "1", "--out", tmp_path / "impact", "--figure", tmp_path / "impact.png", "--json")
    code, out, err = rodbreak(*args)
    assert code == 0, err
    summary = json.loads(out)
    import pandas as pd

    table = pd.read_csv(summary["table"])
    assert len(table) == 6 and set(table["status"]) == {"ok"}
    # the fit is the least-squares line through the per-speed means in log-log
    import numpy as np

    means = table[table["n_fragments"] >= 2].groupby("speed_m_s")["mean_fragment_length_m"].mean()
    slope = np.polyfit(np.log(means.index), np.log(means.to_numpy()), 1)[0]
    assert summary["exponent"] == pytest.approx(slope, abs=0.05 + 2 * summary["exponent_stderr"])
    assert np.isfinite(summary["exponent_stderr"]) and (tmp_path / "impact.png").exists()
    measured = table[table["n_fragments"] >= 2].dropna(subset=["measured_buckling_wavelength_m"])
    wavelengths = measured.groupby("speed_m_s")["measured_buckling_wavelength_m"].mean()
    assert len(wavelengths) == 3   # the buckling wavelength measured in every run
    slope = np.polyfit(np.log(wavelengths.index), np.log(wavelengths.to_numpy()), 1)[0]
    assert summary["wavelength_exponent"] == pytest.approx(slope, abs=0.05 + 2 * summary["wavelength_exponent_stderr"])
    again = json.loads(rodbreak(*args)[1])  # resumed: nothing runs again, the same fit
    assert again["exponent"] == summary["exponent"]


def test_weibull_strength_in_a_sweep_point():
    from rodbreak.experiments.protocols import run_point

    point = {"protocol": "twist", "end_distance": 0.18, "min_fragment_length": 0.03,
             "fracture_model": "paper", "n_elements": 50, "weibull_modulus": 5.0}
    a, b = run_point({**point, "seed": 1}), run_point({**point, "seed": 2})
    assert a != b and run_point({**point, "seed": 1}) == a   # seeded
    with pytest.raises(rb.ParameterError, match="not both"):
        run_point({**point, "seed": 1, "strength_disorder": 0.02})


def test_calibrate_weibull_from_measured_strengths(rodbreak):
    from pathlib import Path

    data = Path(__file__).resolve().parents[1] / "examples" / "data" / "strengths.csv"
    code, out, err = rodbreak("calibrate", "--strengths", data, "--json")
    assert code == 0, err
    fit = json.loads(out)["weibull"]
    # the table was drawn with m = 6 and scale 19 MPa at 24 cm (60 specimens of 6, 12, 24 cm)
    assert abs(fit["weibull_modulus"] - 6.0) < 3 * fit["weibull_modulus_stderr"]
    assert abs(fit["weibull_scale_pa"] - 19e6) < 3 * fit["weibull_scale_pa_stderr"]
    assert fit["reference_length_m"] == pytest.approx(0.24) and fit["n"] == 60


def test_run_with_weibull_strength_reports_it(rodbreak):
    code, out, err = rodbreak("run", "--end-distance", "18cm", "--elements", "50", "--fracture-model", "paper",
                              "--weibull-modulus", "5", "--seed", "2", "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["weibull_modulus"] == 5.0
    code, out, err = rodbreak("run", "--end-distance", "18cm", "--weibull-modulus", "5",
                              "--strength-disorder", "0.02")
    assert code == 2 and "not both" in err
