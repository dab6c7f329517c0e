"""analysis.py on synthetic data with known answers."""

import math

import numpy as np
import pandas as pd
import pytest

import rodbreak as rb
from rodbreak.studies import analysis
from rodbreak.model import theory
from rodbreak.errors import ParameterError


@pytest.fixture
def material():
    return rb.spaghetti()


# --- power laws -----------------------------------------------------------------------------


def test_power_law_weighted_coverage_and_standard_errors():
    """Over many seeds the 2-sigma intervals hold the true exponent ~95% of the time, and the
    standard errors equal the closed forms sigma / sqrt(sum (log x - mean)^2) and sigma / sqrt(n)."""
    rng = np.random.default_rng(1)
    x = np.geomspace(1e-3, 0.5, 12)  # 12 quench speeds, 1 mm/s .. 500 mm/s
    x_ref = float(np.exp(np.mean(np.log(x))))
    p_true, a_true, s_log = -0.25, 0.02, 0.08
    se_p_theory = s_log / math.sqrt(np.sum((np.log(x) - np.log(x).mean()) ** 2))
    inside = []
    for _ in range(300):
        y = a_true * (x / x_ref) ** p_true * np.exp(s_log * rng.normal(size=x.size))
        fit = analysis.fit_power_law(x, y, y_err=s_log * y, reference_x=x_ref)
        inside.append(abs(fit.exponent - p_true) < 2 * fit.exponent_stderr)
    assert fit.exponent_stderr == pytest.approx(se_p_theory, rel=1e-6)
    assert fit.prefactor_stderr == pytest.approx(fit.prefactor * s_log / math.sqrt(x.size), rel=1e-6)
    assert 0.92 < np.mean(inside) < 0.985


def test_power_law_unweighted_recovers_exponent_and_prefactor():
    """Unweighted: the ordinary least-squares closed forms on (log x, log y): slope Sxy / Sxx, standard
    error s / sqrt(Sxx) and se(log a) = s sqrt(1/n + mean^2 / Sxx) with s^2 = SSR / (n - 2)."""
    rng = np.random.default_rng(7)
    x = np.geomspace(1.0, 100.0, 60)
    s_log = 0.05
    y = 3.0 * x ** 0.25 * np.exp(s_log * rng.normal(size=x.size))
    fit = analysis.fit_power_law(x, y)
    lx, ly = np.log(x), np.log(y)
    sxx = np.sum((lx - lx.mean()) ** 2)
    slope = np.sum((lx - lx.mean()) * (ly - ly.mean())) / sxx
    log_a = ly.mean() - slope * lx.mean()
    s = math.sqrt(np.sum((ly - log_a - slope * lx) ** 2) / (x.size - 2))
    assert fit.exponent == pytest.approx(slope, rel=1e-9)
    assert fit.prefactor == pytest.approx(math.exp(log_a), rel=1e-9)
    assert fit.exponent_stderr == pytest.approx(s / math.sqrt(sxx), rel=1e-7)
    assert fit.prefactor_stderr == pytest.approx(fit.prefactor * s * math.sqrt(1 / x.size + lx.mean() ** 2 / sxx),
                                                 rel=1e-7)
    # and the estimate of the noise is the one put in (58 degrees of freedom: 9 % spread)
    assert s == pytest.approx(s_log, rel=0.2)
    assert abs(fit.exponent - 0.25) < 3 * fit.exponent_stderr  # 1.8 sigma for this seed
    assert abs(fit.prefactor - 3.0) < 3 * fit.prefactor_stderr  # correlated with the exponent at x_ref = 1
    assert fit.reduced_chi2 is None and fit.n_points == 60
    np.testing.assert_allclose(analysis.power_law(x, fit.prefactor, fit.exponent),
                               fit.prefactor * x ** fit.exponent, rtol=1e-12)


def test_power_law_exact_data_and_bad_input():
    x = np.array([1.0, 2.0, 4.0, 8.0])
    fit = analysis.fit_power_law(x, 5.0 * x ** -1.5)
    assert fit.exponent == pytest.approx(-1.5, abs=1e-10)
    assert fit.prefactor == pytest.approx(5.0, rel=1e-10)
    with pytest.raises(ParameterError):
        analysis.fit_power_law(x, -x)
    with pytest.raises(ParameterError, match="y_err"):
        analysis.fit_power_law(x, x, y_err=[1.0, np.nan, 1.0, 1.0])


def quench_table(rng, speeds, trials=20, s_rel=0.1):
    """Synthetic quench trials: the smallest fragment is lambda(v) (1 + noise); N = 2..5 pieces."""
    rows = []
    for v in speeds:
        for _ in range(trials):
            smallest = theory.quench_fragment_length(v) * (1.0 + s_rel * rng.normal())
            n = int(rng.integers(2, 6))
            lengths = [smallest] + list(smallest + rng.uniform(0.001, 0.05, n - 1))
            rng.shuffle(lengths)
            rows.append({"speed_m_s": v, "fragment_lengths_m": lengths, "n_fragments": n})
    return pd.DataFrame(rows)


def test_quench_helpers_recover_lambda_scaling():
    rng = np.random.default_rng(3)
    speeds = np.geomspace(1e-3, 0.5, 12)
    table = quench_table(rng, speeds)
    # an unbroken rod (one piece) must not count as a smallest fragment
    table = pd.concat([table, pd.DataFrame([{"speed_m_s": speeds[0], "fragment_lengths_m": [0.24],
                                             "n_fragments": 1}])], ignore_index=True)
    lam = analysis.smallest_fragment_by_speed(table)
    assert list(lam["count"]) == [20] * 12
    np.testing.assert_allclose(lam["speed_m_s"], speeds)
    by_hand = table[table.n_fragments >= 2].groupby("speed_m_s")["fragment_lengths_m"].apply(
        lambda s: np.mean([min(l) for l in s]))
    np.testing.assert_allclose(lam["mean_smallest_length_m"], by_hand.to_numpy(), rtol=1e-12)
    fit = analysis.fit_power_law(lam["speed_m_s"], lam["mean_smallest_length_m"], lam["sem_smallest_length_m"],
                                 reference_x=3e-3)
    assert abs(fit.exponent + 0.25) < 3 * fit.exponent_stderr
    # weighted least squares with absolute log errors w = (mean / sem)^2: se(p) = 1 / sqrt(sum w (lx - <lx>_w)^2)
    w = (lam["mean_smallest_length_m"] / lam["sem_smallest_length_m"]).to_numpy() ** 2
    lx = np.log(lam["speed_m_s"].to_numpy() / 3e-3)
    se_p = 1 / math.sqrt(np.sum(w * (lx - np.sum(w * lx) / np.sum(w)) ** 2))
    assert fit.exponent_stderr == pytest.approx(se_p, rel=1e-7)
    # and it is what the noise predicts: 10 % over sqrt(20) trials per speed (about 0.0167 in log y)
    se_expected = 0.1 / math.sqrt(20) / math.sqrt(np.sum((lx - lx.mean()) ** 2))
    assert fit.exponent_stderr == pytest.approx(se_expected, rel=0.25)
    assert abs(fit.prefactor - 0.03) < 3 * fit.prefactor_stderr

    number = analysis.fragment_number_by_speed(table)
    assert list(number["count"]) == [21] + [20] * 11
    np.testing.assert_allclose(number["mean_fragments"],
                               table.groupby("speed_m_s")["n_fragments"].mean().to_numpy(), rtol=1e-12)
    np.testing.assert_allclose(number["sem_fragments"],
                               table.groupby("speed_m_s")["n_fragments"].sem().to_numpy(), rtol=1e-12)


# --- sigma_c fits -------------------------------------------------------------------------------


def test_fit_critical_stress_recovers_sigma_c_within_error(material):
    rng = np.random.default_rng(11)
    sigma_c = 1.9e7
    twist = rng.uniform(0.0, 0.95 * theory.yield_twist(material, sigma_c), 150)
    kappa_true = theory.critical_curve(twist, material, sigma_c)
    err = 0.4  # 1/m
    kappa = kappa_true + err * rng.normal(size=twist.size)
    fit = analysis.fit_critical_stress(twist, kappa, material, kappa_err=err)
    # linearised standard error: d kappa / d sigma_c = 4 sigma_c / (E^2 r^2 kappa) on Eq. 3
    jac = 4 * sigma_c / ((material.youngs_modulus * material.radius) ** 2 * kappa_true)
    se_theory = err / math.sqrt(np.sum(jac ** 2))
    assert abs(fit.sigma_c - sigma_c) < 2 * fit.stderr
    assert fit.stderr == pytest.approx(se_theory, rel=0.05)
    # exactly: the same closed forms at the fitted sigma_c, and chi^2 / (n - 1) of its residuals
    model = theory.critical_curve(twist, material, fit.sigma_c)
    jac_fit = 4 * fit.sigma_c / ((material.youngs_modulus * material.radius) ** 2 * model)
    assert fit.stderr == pytest.approx(err / math.sqrt(np.sum(jac_fit ** 2)), rel=1e-7)
    assert fit.reduced_chi2 == pytest.approx(np.sum(((kappa - model) / err) ** 2) / (twist.size - 1), rel=1e-9)
    assert 0.75 < fit.reduced_chi2 < 1.3  # 149 degrees of freedom: 1 +- 0.12
    unweighted = analysis.fit_critical_stress(twist, kappa, material)
    assert unweighted.reduced_chi2 is None
    assert abs(unweighted.sigma_c - sigma_c) < 3 * unweighted.stderr
    # without errors the residual spread s^2 = SSR / (n - 1) takes the place of err
    model = theory.critical_curve(twist, material, unweighted.sigma_c)
    jac_fit = 4 * unweighted.sigma_c / ((material.youngs_modulus * material.radius) ** 2 * model)
    s = math.sqrt(np.sum((kappa - model) ** 2) / (twist.size - 1))
    assert unweighted.stderr == pytest.approx(s / math.sqrt(np.sum(jac_fit ** 2)), rel=1e-7)
    assert unweighted.stderr == pytest.approx(se_theory, rel=0.2)


def test_fit_critical_stress_by_criterion(material):
    rng = np.random.default_rng(5)
    sigma_vm = 2.1e7
    twist = rng.uniform(0.0, 0.9 * theory.yield_twist(material, sigma_vm, "von_mises"), 80)
    kappa = theory.critical_curve(twist, material, sigma_vm, "von_mises") * (1 + 0.01 * rng.normal(size=80))
    fit = analysis.fit_critical_stress(twist, kappa, material, criterion="von_mises")
    assert abs(fit.sigma_c - sigma_vm) < 3 * fit.stderr and fit.criterion == "von_mises"
    wrong = analysis.fit_critical_stress(twist, kappa, material, criterion="paper")
    assert abs(wrong.sigma_c - sigma_vm) > 10 * fit.stderr  # the criterion name is used


# --- sector averages -------------------------------------------------------------------------


def points_on_circle(angles, radius, material):
    """(Tw [rad], kappa [1/m]) of stress-plane points at the given angles on a circle of radius [Pa]."""
    x, y = radius * np.cos(angles), radius * np.sin(angles)
    twist = x * math.sqrt(2) * material.length / (material.shear_modulus * material.radius)
    kappa = 2 * y / (material.youngs_modulus * material.radius)
    return twist, kappa


def test_sector_averages_of_points_on_the_ellipse(material):
    sigma_c = 1.9e7
    rays = analysis.SECTOR_RAYS
    assert rays.size == 12 and rays[1] == pytest.approx(math.pi / 22)
    centres = 0.5 * (rays[1:] + rays[:-1])
    half = 0.5 * (rays[1] - rays[0])
    offsets = np.array([-0.8, -0.3, 0.3, 0.8]) * half  # symmetric about each sector centre
    per_sector = np.arange(1, 12)  # sector i gets 4 i points
    angles = np.concatenate([np.repeat(c + offsets, k) for c, k in zip(centres, per_sector)])
    twist, kappa = points_on_circle(angles, sigma_c, material)
    # the points lie on the Eq. 3 ellipse
    np.testing.assert_allclose(kappa, theory.critical_curve(twist, material, sigma_c), rtol=1e-9)
    out = analysis.sector_averages(twist, kappa, material)
    assert len(out) == 11
    assert list(out["count"]) == list(4 * per_sector)
    np.testing.assert_allclose(out["stress_mean"], sigma_c, rtol=1e-12)
    np.testing.assert_allclose(out["stress_std"], 0.0, atol=1e-6 * sigma_c)
    # mean point: on the sector's centre ray, at radius sigma_c <cos(offset)> (chord shortening)
    radius = np.hypot(out["twist_stress_mean"], out["bending_stress_mean"])
    np.testing.assert_allclose(radius, sigma_c * np.mean(np.cos(offsets)), rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(out["bending_stress_mean"], out["twist_stress_mean"]), centres, atol=1e-12)
    # (Tw, kappa) means map to the stress-plane means
    x, y = analysis.stress_plane(out["twist_mean"], out["kappa_mean"], material)
    np.testing.assert_allclose(x, out["twist_stress_mean"], rtol=1e-12)
    np.testing.assert_allclose(y, out["bending_stress_mean"], rtol=1e-12)


def test_sector_averages_custom_rays_edges_and_signs(material):
    angles = np.array([0.1, 0.2, 0.7, math.pi / 2])
    twist, kappa = points_on_circle(angles, 1.0e7, material)
    twist[1] = -twist[1]  # the sign of the twist does not matter
    out = analysis.sector_averages(twist, kappa, material, ray_angles=[0.0, 0.5, math.pi / 2])
    assert list(out["count"]) == [2, 2]  # zero twist (angle pi/2) falls in the last sector
    np.testing.assert_allclose(out["twist_mean"], [np.abs(twist[:2]).mean(), twist[2:].mean()], rtol=1e-12)
    np.testing.assert_allclose(out["kappa_std"], [np.std(kappa[:2], ddof=1), np.std(kappa[2:], ddof=1)], rtol=1e-12)
    empty = analysis.sector_averages(twist[:2], kappa[:2], material, ray_angles=[0.0, 0.5, 1.0])
    assert list(empty["count"]) == [2, 0] and np.isnan(empty.loc[1, "stress_mean"])
    with pytest.raises(ParameterError, match="ray_angles"):
        analysis.sector_averages(twist, kappa, material, ray_angles=[0.5, 0.2])


# --- phase diagram, binary line, C ------------------------------------------------------------


def test_phase_diagram_bin_means():
    rows = [  # (twist, kappa, n_fragments)
        (0.5, 12.0, 3), (0.6, 13.0, 4), (0.7, 12.5, 5),   # bin (0-2 rad, 10-15 1/m)
        (0.4, 6.0, 2),                                    # bin (0-2, 5-10)
        (5.0, 6.0, 2), (5.5, 7.0, 2), (4.5, 8.0, 3), (5.2, 9.0, 2), (5.8, 9.5, 1),  # bin (4-6, 5-10)
        (7.0, 9.0, 2),                                    # outside the twist edges: left out
    ]
    table = pd.DataFrame(rows, columns=["twist_rad", "kappa_c_per_m", "n_fragments"])
    table["other"] = 1.0
    out = analysis.phase_diagram(table, twist_bins=[0, 2, 4, 6], kappa_bins=[5, 10, 15])
    assert len(out) == 3
    out = out.set_index(["twist_mid", "kappa_mid"])
    cell = out.loc[(1.0, 12.5)]
    assert cell["count"] == 3 and cell["mean_fragments"] == pytest.approx(4.0)
    assert cell["sem_fragments"] == pytest.approx(1.0 / math.sqrt(3))
    assert cell["binary_fraction"] == 0.0
    cell = out.loc[(5.0, 7.5)]
    assert cell["count"] == 5 and cell["mean_fragments"] == pytest.approx(2.0)
    assert cell["binary_fraction"] == pytest.approx(0.6)  # binary = exactly two pieces
    assert out["count"].sum() == 9
    counted = analysis.phase_diagram(table, twist_bins=2, kappa_bins=1)
    assert counted["count"].sum() == 10 and len(counted) == 2
    assert counted["twist_lo"].min() < 0.4 and counted["twist_hi"].max() >= 7.0
    assert out.loc[(1.0, 7.5)]["count"] == 1 and math.isnan(out.loc[(1.0, 7.5)]["sem_fragments"])
    with pytest.raises(ParameterError, match="n_pieces"):
        analysis.phase_diagram(table, fragments="n_pieces")


def test_binary_line_and_estimate_C(material):
    line = analysis.binary_line(material, C=1.5, n_points=11)
    assert line["twist_rad"].iloc[-1] == pytest.approx(theory.yield_twist(material))
    np.testing.assert_allclose(line["binary_limit_per_m"],
                               theory.binary_curvature_limit(line["twist_rad"], material, 1.5))
    np.testing.assert_allclose(line["critical_curvature_per_m"][:-1],
                               theory.critical_curve(line["twist_rad"][:-1], material))
    values = np.array([1.4, 1.5, 1.6, 1.55])
    table = pd.DataFrame({"C": list(values) + [None]})
    est = analysis.estimate_C(table)
    assert est.count == 4
    assert est.value == pytest.approx(values.mean())
    assert est.stderr == pytest.approx(values.std(ddof=1) / 2.0)


def test_fragment_distribution_sums_to_one():
    rng = np.random.default_rng(2)
    table = pd.DataFrame({"twist_rad": rng.choice([0.0, 3.0, 5.0], 200), "speed_m_s": rng.choice([1e-3, 1e-2], 200),
                          "n_fragments": rng.integers(2, 7, 200)})
    dist = analysis.fragment_distribution(table, by=["twist_rad", "speed_m_s"])
    sums = dist.groupby(["twist_rad", "speed_m_s"])["probability"].sum()
    assert len(sums) == 6
    np.testing.assert_allclose(sums, 1.0, rtol=1e-12)
    assert dist["count"].sum() == 200
    one = dist[(dist.twist_rad == 3.0) & (dist.speed_m_s == 1e-2) & (dist.n_fragments == 4)]["count"].item()
    assert one == ((table.twist_rad == 3.0) & (table.speed_m_s == 1e-2) & (table.n_fragments == 4)).sum()
    single = analysis.fragment_distribution(table, by="twist_rad")
    assert single.groupby("twist_rad")["probability"].sum().tolist() == pytest.approx([1.0] * 3)
