"""Calibration from bench measurements (rodbreak.studies.calibrate): round trips on synthetic data, Monte Carlo
and finite-difference checks of the propagated uncertainties, the decay fit, CSV unit parsing and the
trials import against the closed-form elastica."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigvals
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

import rodbreak as rb
from rodbreak.studies import calibrate as cal
from rodbreak.solvers import statics
from rodbreak.errors import ParameterError

E, MU, R, RHO, G = 3.8e9, 1.46e9, 0.7e-3, 1500.0, 9.80665      # G: standard gravity [m/s^2]
I = math.pi * R ** 4 / 4
J = 2 * I
I0 = 2.0e-6
DATA = Path(__file__).resolve().parents[1] / "examples" / "data"
FIXED_PINNED_K = math.pi / brentq(lambda x: math.tan(x) - x, 4.0, 4.6)   # pi / (first root of tan x = x)


def buckling_masses(lengths, youngs=E, radius=R, k=1.0):
    """Scale masses [kg] at buckling, m g = pi^2 E I / (K l)^2."""
    return math.pi ** 3 * youngs * radius ** 4 / 4 / (G * (k * np.asarray(lengths)) ** 2)


def pendulum_omegas(lengths, shear=MU, radius=R, inertia=I0):
    """omega [rad/s] = sqrt(mu J / (I_0 l))."""
    return np.sqrt(shear * math.pi * radius ** 4 / 2 / (inertia * np.asarray(lengths)))


def central_differences(f, x, h=1e-6):
    """Partial derivatives (p,) of f at x (p,) by central differences of relative step h."""
    x = np.asarray(x, dtype=float)
    steps = np.diag(h * np.abs(x))
    return np.array([(f(x + step) - f(x - step)) / (2 * step[i]) for i, step in enumerate(steps)])


def first_order_stderr(f, x, sigma):
    """sqrt(sum (df/dx_i sigma_i)^2) for independent inputs x (p,) with standard errors sigma (p,)."""
    return float(np.sqrt(np.sum((central_differences(f, x) * np.asarray(sigma)) ** 2)))


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def write_columns(tmp_path, name, header, *columns):
    """A CSV with the header line and the columns (n,) written at full precision."""
    rows = "".join(",".join(f"{float(v):.17g}" for v in row) + "\n" for row in zip(*columns))
    return write(tmp_path, name, header + "\n" + rows)


# --- estimates -------------------------------------------------------------------------------

def test_estimate_components_and_covariance():
    r = cal.measured(1.0, 0.1, "radius")
    a = cal.propagate(2.0, [(3.0, r)])
    b = cal.propagate(5.0, [(-2.0, r), (1.0, cal.Estimate(0.0, 0.4))])
    assert a.stderr == pytest.approx(0.3) and b.stderr == pytest.approx(math.hypot(0.2, 0.4))
    assert cal.covariance(a, b) == pytest.approx(-0.06)
    assert cal.correlation(a, a) == pytest.approx(1.0)
    # independent stderrs do not correlate; exact numbers carry no error
    assert cal.covariance(cal.Estimate(1.0, 0.1), cal.Estimate(1.0, 0.1)) == 0.0
    assert cal.as_estimate(3.0, "x").stderr == 0.0
    with pytest.raises(ParameterError, match="x must be"):
        cal.as_estimate("abc", "x")
    assert str(cal.Estimate(1.5e-3, 2.5e-5, 4, "m")) == "0.0015 ± 2.5e-05 m (n=4)"


def test_named_source_correlates_separate_calls_like_the_cli():
    """A float radius with its stderr, passed to each fit, is one shared source: cov = (2 rho s / r)(4 E s / r)."""
    sigma_r = 0.01e-3
    lengths = np.full(4, 0.24)
    rho = cal.density_from_weighing(RHO * math.pi * R ** 2 * lengths, lengths, R, sigma_r)
    lb = np.linspace(0.08, 0.24, 6)
    e = cal.youngs_modulus_from_buckling(lb, buckling_masses(lb), R, sigma_r).youngs_modulus
    assert rho.stderr == pytest.approx(2 * RHO * sigma_r / R, rel=1e-9)
    assert e.stderr == pytest.approx(4 * E * sigma_r / R, rel=1e-9)
    assert cal.covariance(rho, e) == pytest.approx(8 * RHO * E * (sigma_r / R) ** 2, rel=1e-9)
    assert cal.correlation(rho, e) == pytest.approx(1.0, abs=1e-9)
    unshared = cal.density_from_weighing(RHO * math.pi * R ** 2 * lengths, lengths, cal.Estimate(R, sigma_r))
    assert cal.covariance(unshared, e) == 0.0 and unshared.stderr == pytest.approx(rho.stderr, rel=1e-12)


def test_propagated_errors_match_finite_differences():
    """b = 3 I_0 gamma / (rho J l) and b / (pi sqrt(mu / rho) / L) against central differences."""
    x = np.array([0.31, 2.1e-6, 1480.0, 0.69e-3, 0.2])                  # gamma, I_0, rho, r, l
    sigma = np.array([0.004, 0.05e-6, 30.0, 0.01e-3, 1e-3])
    inputs = [cal.Estimate(v, s) for v, s in zip(x, sigma)]
    b = cal.twist_damping_from_pendulum(*inputs)

    def damping(v):
        return 3 * v[1] * v[0] / (v[2] * math.pi * v[3] ** 4 / 2 * v[4])

    assert b.value == pytest.approx(damping(x), rel=1e-12)
    assert b.stderr == pytest.approx(first_order_stderr(damping, x, sigma), rel=1e-6)
    y = np.array([1.7e4, 1.45e9, 1480.0, 0.24])                            # b, mu, rho, L
    sigma_y = np.array([800.0, 0.08e9, 30.0, 1e-3])
    ratio = cal.critical_damping_ratio(*[cal.Estimate(v, s) for v, s in zip(y, sigma_y)])

    def ratio_of(v):
        return v[0] * v[3] / (math.pi * math.sqrt(v[1] / v[2]))

    assert ratio.value == pytest.approx(ratio_of(y), rel=1e-12)
    assert ratio.stderr == pytest.approx(first_order_stderr(ratio_of, y, sigma_y), rel=1e-6)


# --- Euler buckling ---------------------------------------------------------------------------

@pytest.mark.parametrize("ends, k", [("pinned-pinned", 1.0), ("fixed-free", 2.0), ("fixed-fixed", 0.5),
                                     ("pinned_fixed", FIXED_PINNED_K),
                                     ("clamped-free", 2.0), (0.8, 0.8)])
def test_buckling_round_trip_exact(ends, k):
    lengths = np.linspace(0.08, 0.24, 9)
    fit = cal.youngs_modulus_from_buckling(lengths, buckling_masses(lengths, k=k), R, end_conditions=ends)
    assert fit.effective_length_factor == pytest.approx(k, rel=1e-12)
    assert fit.youngs_modulus.value == pytest.approx(E, rel=1e-10)
    assert fit.per_sample == pytest.approx(np.full(9, E), rel=1e-10)
    assert fit.per_sample_mean.value == pytest.approx(E, rel=1e-10)
    assert fit.youngs_modulus.stderr < 1e-6 * E


def test_fixed_pinned_factor_solves_tan_x_equals_x():
    x = math.pi / cal.effective_length_factor("fixed-pinned")
    assert math.tan(x) == pytest.approx(x, rel=1e-12) and 4.49 < x < 4.5
    with pytest.raises(ParameterError, match="end_conditions"):
        cal.effective_length_factor("glued-free")


def test_buckling_with_noise_recovers_e_and_reports_its_error():
    rng = np.random.default_rng(1)
    lengths = np.linspace(0.08, 0.24, 20)
    sigma = 2e-3                                                   # 2 g scale noise
    x = 1 / lengths ** 2
    expected_fit_error = E * sigma / math.sqrt(np.sum(x * x)) / (buckling_masses(1.0))  # dE = (E/S) dS
    values, stderrs = [], []
    for _ in range(300):
        masses = buckling_masses(lengths) + sigma * rng.standard_normal(lengths.size)
        fit = cal.youngs_modulus_from_buckling(lengths, masses, R)
        values.append(fit.youngs_modulus.value)
        stderrs.append(fit.youngs_modulus.stderr)
    values = np.array(values)
    assert abs(values[0] - E) < 3 * stderrs[0]
    assert np.mean(values) == pytest.approx(E, abs=3 * np.std(values) / math.sqrt(values.size))
    assert np.mean(stderrs) == pytest.approx(expected_fit_error, rel=0.05)   # scatter-based error is right
    assert np.std(values, ddof=1) == pytest.approx(expected_fit_error, rel=0.12)
    # the absolute (given mass_stderr) error is exactly what the noise implies
    fit = cal.youngs_modulus_from_buckling(lengths, masses, R, mass_stderr=sigma)
    assert fit.youngs_modulus.stderr == pytest.approx(expected_fit_error, rel=1e-9)
    assert fit.slope.residuals.shape == (20,)


def test_buckling_radius_error_matches_monte_carlo():
    rng = np.random.default_rng(2)
    lengths = np.linspace(0.08, 0.24, 12)
    sigma_m, sigma_r = 1e-3, 0.02e-3
    values = []
    for _ in range(400):
        masses = buckling_masses(lengths) + sigma_m * rng.standard_normal(lengths.size)
        values.append(cal.youngs_modulus_from_buckling(lengths, masses, R + sigma_r * rng.standard_normal(),
                                                       mass_stderr=sigma_m).youngs_modulus.value)
    fit = cal.youngs_modulus_from_buckling(lengths, buckling_masses(lengths), R, sigma_r, mass_stderr=sigma_m)
    radius_part = 4 * E * sigma_r / R
    assert fit.youngs_modulus.components["radius"] == pytest.approx(-radius_part, rel=1e-9)
    assert fit.youngs_modulus.stderr > radius_part
    assert np.std(values, ddof=1) == pytest.approx(fit.youngs_modulus.stderr, rel=0.1)


def test_buckling_per_sample_mean_is_the_papers_way():
    rng = np.random.default_rng(3)
    lengths = np.linspace(0.08, 0.24, 20)
    masses = buckling_masses(lengths) * (1 + 0.07 * rng.standard_normal(20))
    fit = cal.youngs_modulus_from_buckling(lengths, masses, R, 0.01e-3)
    per = masses * G * lengths ** 2 / (math.pi ** 2 * I)
    assert fit.per_sample == pytest.approx(per, rel=1e-12)
    scatter = np.std(per, ddof=1) / math.sqrt(20)
    assert fit.per_sample_mean.value == pytest.approx(np.mean(per), rel=1e-12)
    assert fit.per_sample_mean.stderr == pytest.approx(math.hypot(scatter, 4 * np.mean(per) * 0.01 / 0.7))
    assert abs(fit.per_sample_mean.value - fit.youngs_modulus.value) < 3 * fit.per_sample_mean.stderr


def test_buckling_rejects_bad_input():
    with pytest.raises(ParameterError, match="masses must have one value per sample"):
        cal.youngs_modulus_from_buckling([0.1, 0.2], [0.1], R)
    with pytest.raises(ParameterError, match="lengths must be"):
        cal.youngs_modulus_from_buckling([0.1, -0.2], [0.1, 0.2], R)
    with pytest.raises(ParameterError, match="at least 2 samples"):
        cal.youngs_modulus_from_buckling([0.1], [0.1], R)


# --- torsion pendulum, nu ----------------------------------------------------------------------

def test_pendulum_round_trip_exact_and_noisy():
    lengths = np.array([0.10, 0.14, 0.18, 0.22, 0.24])
    fit = cal.shear_modulus_from_pendulum(lengths, pendulum_omegas(lengths), I0, R)
    assert fit.shear_modulus.value == pytest.approx(MU, rel=1e-10)
    assert fit.per_sample == pytest.approx(np.full(5, MU), rel=1e-10)
    rng = np.random.default_rng(4)
    sigma_w = 0.2                                                        # rad/s
    values, stderrs = [], []
    for _ in range(300):
        omegas = pendulum_omegas(lengths) + sigma_w * rng.standard_normal(5)
        est = cal.shear_modulus_from_pendulum(lengths, omegas, I0, R, frequency_stderr=sigma_w).shear_modulus
        values.append(est.value)
        stderrs.append(est.stderr)
    assert abs(values[0] - MU) < 3 * stderrs[0]
    assert np.std(values, ddof=1) == pytest.approx(np.mean(stderrs), rel=0.12)


def test_pendulum_inertia_and_radius_errors_propagate():
    lengths = np.array([0.10, 0.15, 0.20])
    fit = cal.shear_modulus_from_pendulum(lengths, pendulum_omegas(lengths), I0, R,
                                          inertia_stderr=0.02 * I0, radius_stderr=0.01 * R)
    assert fit.shear_modulus.stderr == pytest.approx(MU * math.hypot(0.02, 0.04), rel=1e-6)


def test_poisson_ratio_paper_numbers():
    independent = cal.poisson_ratio_from_moduli(cal.Estimate(3.8e9, 0.3e9), cal.Estimate(1.5e9, 0.2e9))
    assert independent.value == pytest.approx(3.8 / 3.0 - 1)
    ratio = 3.8 / 3.0
    assert independent.stderr == pytest.approx(ratio * math.hypot(0.3 / 3.8, 0.2 / 1.5))   # 0.196
    # with the standard errors of the means (20 buckling, 5 pendulum samples) it is the paper's +-0.1
    of_means = cal.poisson_ratio_from_moduli(cal.Estimate(3.8e9, 0.3e9 / math.sqrt(20)),
                                             cal.Estimate(1.5e9, 0.2e9 / math.sqrt(5)))
    assert 0.05 < of_means.stderr < 0.1 < independent.stderr


def test_poisson_ratio_matches_monte_carlo_for_independent_moduli():
    rng = np.random.default_rng(5)
    e, mu = cal.Estimate(3.8e9, 0.1e9), cal.Estimate(1.5e9, 0.05e9)
    samples = rng.normal(e.value, e.stderr, 200_000) / (2 * rng.normal(mu.value, mu.stderr, 200_000)) - 1
    nu = cal.poisson_ratio_from_moduli(e, mu)
    assert np.std(samples) == pytest.approx(nu.stderr, rel=0.03)


def test_poisson_ratio_is_covariance_aware_through_the_shared_radius():
    """E and mu from the same caliper radius: the radius cancels in E / mu; Monte Carlo of the whole chain."""
    rng = np.random.default_rng(6)
    lb = np.linspace(0.08, 0.24, 10)
    lp = np.array([0.10, 0.15, 0.20, 0.24])
    sigma_m, sigma_w, sigma_r = 1e-3, 0.1, 0.03e-3            # radius error dominates E and mu
    nus = []
    for _ in range(300):
        r_meas = R + sigma_r * rng.standard_normal()
        e = cal.youngs_modulus_from_buckling(lb, buckling_masses(lb) + sigma_m * rng.standard_normal(10),
                                             r_meas, mass_stderr=sigma_m)
        mu = cal.shear_modulus_from_pendulum(lp, pendulum_omegas(lp) + sigma_w * rng.standard_normal(4),
                                             I0, r_meas, frequency_stderr=sigma_w)
        nus.append(cal.poisson_ratio_from_moduli(e, mu).value)
    e = cal.youngs_modulus_from_buckling(lb, buckling_masses(lb), R, sigma_r, mass_stderr=sigma_m)
    mu = cal.shear_modulus_from_pendulum(lp, pendulum_omegas(lp), I0, R, radius_stderr=sigma_r,
                                         frequency_stderr=sigma_w)
    nu = cal.poisson_ratio_from_moduli(e, mu)
    naive = cal.poisson_ratio_from_moduli(cal.Estimate(e.youngs_modulus.value, e.youngs_modulus.stderr),
                                          cal.Estimate(mu.shear_modulus.value, mu.shear_modulus.stderr))
    assert nu.value == pytest.approx(E / (2 * MU) - 1, rel=1e-9)
    assert cal.correlation(e.youngs_modulus, mu.shear_modulus) > 0.8
    assert "radius" not in nu.components or abs(nu.components["radius"]) < 1e-12
    assert np.std(nus, ddof=1) == pytest.approx(nu.stderr, rel=0.12)
    assert naive.stderr > 2.5 * nu.stderr


# --- density and radius -------------------------------------------------------------------------

def test_density_and_radius():
    lengths = np.full(10, 0.24)
    masses = RHO * math.pi * R ** 2 * lengths
    rho = cal.density_from_weighing(masses, lengths, R, radius_stderr=0.01 * R)
    assert rho.value == pytest.approx(RHO, rel=1e-12)
    assert rho.stderr == pytest.approx(0.02 * RHO, rel=1e-9) and rho.n == 10
    radius = cal.radius_from_diameters([1.38e-3, 1.40e-3, 1.42e-3])
    assert radius.value == pytest.approx(0.70e-3) and radius.stderr == pytest.approx(0.01e-3 / math.sqrt(3))
    # a radius Estimate from calipers correlates density with E through the shared source
    fit = cal.youngs_modulus_from_buckling([0.1, 0.2], buckling_masses([0.1, 0.2]), radius)
    assert cal.correlation(cal.density_from_weighing(masses, lengths, radius), fit.youngs_modulus) > 0.99
    with pytest.raises(ParameterError, match="radius_stderr must be 0"):
        cal.density_from_weighing(masses, lengths, radius, radius_stderr=1e-5)


def test_density_matches_monte_carlo():
    rng = np.random.default_rng(7)
    lengths = np.full(8, 0.24)
    sigma_r = 0.02e-3
    values = [cal.density_from_weighing(RHO * math.pi * R ** 2 * lengths * (1 + 0.03 * rng.standard_normal(8)),
                                        lengths, R + sigma_r * rng.standard_normal()).value for _ in range(2000)]
    predicted = RHO * math.hypot(0.03 / math.sqrt(8), 2 * sigma_r / R)
    assert np.std(values, ddof=1) == pytest.approx(predicted, rel=0.07)


# --- pendulum decay and twist damping ------------------------------------------------------------

@pytest.mark.parametrize("phase", [-3.1, -1.2, 0.0, 2.0, 3.1])
def test_decay_fit_exact_without_noise(phase):
    t = np.linspace(0.5, 4.5, 600)
    theta = cal.damped_oscillation(t - 0.5, 0.3, 0.4, 25.0, phase, 0.015)
    fit = cal.fit_damped_oscillation(t, theta)
    for estimate, value in ((fit.decay_rate, 0.4), (fit.angular_frequency, 25.0), (fit.amplitude, 0.3),
                            (fit.phase, phase), (fit.offset, 0.015)):
        assert estimate.value == pytest.approx(value, rel=1e-10, abs=1e-12)
    assert fit.natural_frequency.value == pytest.approx(math.hypot(25.0, 0.4), rel=1e-10)
    assert fit.model(t) == pytest.approx(theta, abs=1e-12)


def test_decay_fit_with_noise_recovers_gamma_and_omega():
    rng = np.random.default_rng(8)
    t = np.arange(0.0, 4.0, 0.01)
    clean = cal.damped_oscillation(t, 0.35, 0.32, 37.1, 0.4, 0.01)
    gammas, omegas, errors = [], [], []
    for _ in range(60):
        fit = cal.fit_damped_oscillation(t, clean + 0.005 * rng.standard_normal(t.size))
        gammas.append(fit.decay_rate.value)
        omegas.append(fit.angular_frequency.value)
        errors.append((fit.decay_rate.stderr, fit.angular_frequency.stderr))
    gamma_err, omega_err = np.mean(errors, axis=0)
    assert abs(gammas[0] - 0.32) < 3 * errors[0][0] and abs(omegas[0] - 37.1) < 3 * errors[0][1]
    assert np.std(gammas, ddof=1) == pytest.approx(gamma_err, rel=0.25)
    assert np.std(omegas, ddof=1) == pytest.approx(omega_err, rel=0.25)
    assert fit.residuals.shape == t.shape and fit.covariance.shape == (5, 5)
    assert np.std(fit.residuals) == pytest.approx(0.005, rel=0.1)
    # the parameters carry the fit covariance (A, gamma, omega_d, phi, c): omega_0 = hypot(omega_d, gamma)
    cov = fit.covariance
    parameters = (fit.amplitude, fit.decay_rate, fit.angular_frequency, fit.phase, fit.offset)
    carried = np.array([[cal.covariance(a, b) for b in parameters] for a in parameters])
    assert carried == pytest.approx(cov, rel=1e-9, abs=1e-12 * np.abs(cov).max())
    w0 = fit.natural_frequency.value
    gradient = np.array([0.0, fit.decay_rate.value / w0, fit.angular_frequency.value / w0, 0.0, 0.0])
    assert fit.natural_frequency.stderr == pytest.approx(math.sqrt(gradient @ cov @ gradient), rel=1e-9)


def test_decay_fit_rejects_overdamped_or_short_trace():
    t = np.linspace(0, 1, 200)
    with pytest.raises(ParameterError, match="at least 2 oscillation periods"):
        cal.fit_damped_oscillation(t, np.exp(-5 * t))
    with pytest.raises(ParameterError, match="strictly increasing"):
        cal.fit_damped_oscillation(t[::-1], np.cos(40 * t))


def pendulum_decay_rate(b, length, inertia, n=40):
    """Slowest decay rate [1/s] of a clamped rod (twist damping 2 b rho J theta_t per length) with a disc I_0."""
    h = length / n
    mass = np.full(n, RHO * J * h)
    mass[-1] = RHO * J * h / 2 + inertia
    damping = np.full(n, 2 * b * RHO * J * h)          # lumped 2 b rho J per length
    damping[-1] = b * RHO * J * h
    k = MU * J / h
    stiffness = np.diag(np.full(n, 2 * k)) - np.diag(np.full(n - 1, k), 1) - np.diag(np.full(n - 1, k), -1)
    stiffness[-1, -1] = k
    system = np.block([[np.zeros((n, n)), np.eye(n)],
                       [-stiffness / mass[:, None], -np.diag(damping / mass)]])
    roots = eigvals(system)
    oscillating = roots[np.abs(roots.imag) > 0]
    slowest = oscillating[np.argmin(np.abs(oscillating.imag))]
    return -slowest.real


def test_pendulum_damping_model_against_the_damped_rod():
    """gamma = b rho J l / (3 I_0) for the rod with distributed twist damping and a heavy pendulum."""
    b, length = 1.68e4, 0.2
    gamma = pendulum_decay_rate(b, length, I0)
    assert gamma == pytest.approx(b * RHO * J * length / (3 * I0), rel=1e-3)
    recovered = cal.twist_damping_from_pendulum(gamma, I0, RHO, R, length)
    assert recovered.value == pytest.approx(b, rel=1e-3)


def test_twist_damping_errors_and_rod_mode():
    gamma = cal.Estimate(0.3, 0.003)
    b = cal.twist_damping_from_pendulum(gamma, cal.measured(I0, 0.02 * I0, "I0"), RHO,
                                        cal.measured(R, 0.01 * R, "radius"), 0.2)
    assert b.value == pytest.approx(3 * I0 * 0.3 / (RHO * J * 0.2))
    assert b.relative_error == pytest.approx(math.sqrt(0.01 ** 2 + 0.02 ** 2 + 0.04 ** 2))
    with pytest.raises(ParameterError, match="moment_of_inertia must be"):
        cal.twist_damping_from_pendulum(0.3, 1e-12, RHO, R, 0.2)
    mode = cal.twist_damping_from_rod_mode(gamma)
    assert mode.value == 0.3 and mode.stderr == 0.003 and mode.unit == "1/s"
    noodle = rb.spaghetti()
    ratio = cal.critical_damping_ratio(noodle.twist_damping, noodle.shear_modulus, noodle.density, noodle.length)
    assert ratio.value == pytest.approx(noodle.twist_damping / noodle.critical_twist_damping, rel=1e-12)
    assert 1.2 < ratio.value < 1.4          # the preset's b is about 1.3 times critical


# --- assembling a Material ------------------------------------------------------------------------

def test_calibrate_material_assembles_constants_and_uncertainties():
    lb = np.linspace(0.08, 0.24, 6)
    lp = np.array([0.1, 0.2])
    radius = cal.measured(R, 0.01 * R, "radius")
    e = cal.youngs_modulus_from_buckling(lb, buckling_masses(lb), radius)
    mu = cal.shear_modulus_from_pendulum(lp, pendulum_omegas(lp), I0, radius)
    rho = cal.density_from_weighing(np.full(3, RHO * math.pi * R ** 2 * 0.24), np.full(3, 0.24), radius)
    result = cal.calibrate_material(0.24, radius, rho, e, mu, twist_damping=1.68e4, critical_stress=1.9e7)
    m = result.material
    assert isinstance(m, rb.Material)
    assert m.youngs_modulus == pytest.approx(E) and m.shear_modulus == pytest.approx(MU)
    assert m.density == pytest.approx(RHO) and m.critical_stress == 1.9e7
    u = result.uncertainties
    assert u["youngs_modulus"] == pytest.approx(0.04 * E) and u["shear_modulus"] == pytest.approx(0.04 * MU)
    assert u["poisson_ratio"] == pytest.approx(0.0, abs=1e-12)      # radius cancels in E / mu
    # c_theta = sqrt(mu / rho) ~ r^-1: the shared radius error enters halfway between -2 (mu) and +1 (rho)
    assert u["twist_wave_speed"] == pytest.approx(0.01 * m.twist_wave_speed, rel=1e-9)
    assert result.estimates["critical_damping_ratio"].value == pytest.approx(1.68e4 / m.critical_twist_damping)
    assert list(result.table().columns) == ["value", "stderr", "relative_error", "n", "unit"]
    by_nu = cal.calibrate_material(0.24, R, RHO, cal.Estimate(E, 0.1e9), poisson_ratio=0.3)
    assert by_nu.material.poisson_ratio == 0.3
    assert by_nu.uncertainties["shear_modulus"] == pytest.approx(0.1e9 / 2.6)
    with pytest.raises(ParameterError, match="exactly one of"):
        cal.calibrate_material(0.24, R, RHO, E)
    with pytest.raises(ParameterError, match="poisson_ratio"):
        cal.calibrate_material(0.24, R, RHO, E, shear_modulus=E / 4)  # nu = 1


# --- bench CSVs -------------------------------------------------------------------------------------

def test_csv_units_cm_vs_m_and_g_vs_kg(tmp_path):
    lengths = np.linspace(0.08, 0.24, 5)
    masses = buckling_masses(lengths)
    in_cm = write_columns(tmp_path, "cm.csv", "# comment line\nlength [cm],mass [g]", lengths * 100, masses * 1e3)
    in_m = write_columns(tmp_path, "m.csv", "length [m], mass [kg]", lengths, masses)
    a = cal.read_bench_table(in_cm, {"length": "m", "mass": "kg"})
    b = cal.read_bench_table(in_m, {"length": "m", "mass": "kg"})
    assert a["length"].to_numpy() == pytest.approx(lengths, rel=1e-14)
    assert a["mass"].to_numpy() == pytest.approx(b["mass"].to_numpy(), rel=1e-14)
    assert cal.buckling_from_csv(in_cm, R).youngs_modulus.value == pytest.approx(E, rel=1e-10)


def test_csv_wrong_or_missing_units_rejected(tmp_path):
    wrong = write(tmp_path, "wrong.csv", "length [s],mass [g]\n0.1,5\n0.2,2\n")
    with pytest.raises(ParameterError, match=r"column 'length \[s\]' must have units of \[length\]"):
        cal.buckling_from_csv(wrong, R)
    bare = write(tmp_path, "bare.csv", "length,mass [g]\n0.1,5\n0.2,2\n")
    with pytest.raises(ParameterError, match="needs its unit"):
        cal.buckling_from_csv(bare, R)
    unknown = write(tmp_path, "unknown.csv", "length [furlongz],mass [g]\n0.1,5\n0.2,2\n")
    with pytest.raises(ParameterError, match="unknown unit"):
        cal.buckling_from_csv(unknown, R)
    missing = write(tmp_path, "missing.csv", "length [cm]\n10\n")
    with pytest.raises(ParameterError, match="must have a column 'mass"):
        cal.buckling_from_csv(missing, R)
    hertz = write(tmp_path, "hz.csv", "length [cm],angular_frequency [Hz]\n10,5\n20,3\n")
    with pytest.raises(ParameterError, match="frequency \\[Hz\\]"):
        cal.pendulum_from_csv(hertz, I0, R)


def test_pendulum_csv_period_frequency_and_angular_agree(tmp_path):
    lengths = np.array([0.10, 0.15, 0.20])
    omegas = pendulum_omegas(lengths)
    files = [write_columns(tmp_path, "w.csv", "length [cm],angular_frequency [rad/s]", lengths * 100, omegas),
             write_columns(tmp_path, "f.csv", "length [cm],frequency [Hz]", lengths * 100, omegas / (2 * math.pi)),
             write_columns(tmp_path, "p.csv", "length [mm],period [ms]", lengths * 1e3, 2e3 * math.pi / omegas)]
    for path in files:
        assert cal.pendulum_from_csv(path, I0, R).shear_modulus.value == pytest.approx(MU, rel=1e-10)


def test_decay_csv_degrees_vs_radians(tmp_path):
    t = np.arange(0.0, 2.0, 0.005)
    theta = cal.damped_oscillation(t, 0.3, 0.5, 30.0, 0.2, 0.0)
    deg = write_columns(tmp_path, "deg.csv", "time [ms],angle [deg]", t * 1e3, np.degrees(theta))
    rad = write_columns(tmp_path, "rad.csv", "time [s],angle [rad]", t, theta)
    for path in (deg, rad):
        fit = cal.decay_from_csv(path)
        assert fit.amplitude.value == pytest.approx(0.3, rel=1e-9)
        assert fit.decay_rate.value == pytest.approx(0.5, rel=1e-9)


# --- measured trials ----------------------------------------------------------------------------------

def elastica_curvature(end_distance, length):
    """kappa_max [1/m] of the pinned-pinned elastica: d / L = 2 E(m) / K(m) - 1, kappa_max L = 4 sqrt(m) K(m)."""
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - end_distance / length, 1e-12, 0.8)
    return 4 * math.sqrt(m) * ellipk(m) / length


def test_trials_import_against_elastica_and_direct_equilibria(tmp_path):
    path = write(tmp_path, "trials.csv", "twist [deg],end_distance [cm],fragments,speed [mm/s]\n"
                 "0,17.0,4,2.5\n180,19.5,3,2.5\n90,18.0,3,3\n330,23.0,2,1\n0,21.0,2,1\n")
    material = rb.spaghetti()
    table = cal.import_trials(path, material)
    assert list(table.columns) == ["twist_rad", "end_distance_m", "n_fragments", "speed_m_s", "kappa_c_per_m"]
    assert table["twist_rad"].to_numpy() == pytest.approx(np.radians([0, 180, 90, 330, 0]), rel=1e-14)
    assert table["end_distance_m"].to_numpy() == pytest.approx([0.17, 0.195, 0.18, 0.23, 0.21], rel=1e-14)
    assert table["n_fragments"].tolist() == [4, 3, 3, 2, 2]
    assert table["speed_m_s"].to_numpy() == pytest.approx([2.5e-3, 2.5e-3, 3e-3, 1e-3, 1e-3])
    kappa = table["kappa_c_per_m"].to_numpy()
    # untwisted: the closed-form elastica (to the discretisation error of the rod)
    for row in (0, 4):
        assert kappa[row] == pytest.approx(elastica_curvature(table["end_distance_m"][row], material.length),
                                           rel=1e-3)
    # twisted: the equilibrium solved directly at (D, Tw), not along the loading history
    for row in (1, 2, 3):
        direct = statics.equilibrium(material, table["end_distance_m"][row], table["twist_rad"][row])
        assert kappa[row] == pytest.approx(direct.kappa_max, rel=1e-7)
    assert kappa[0] > kappa[2] > kappa[1] > kappa[3]     # more twist, straighter at fracture


def test_trials_import_validation(tmp_path):
    no_speed = write(tmp_path, "a.csv", "twist [rad],end_distance [m],fragments\n0.5,0.2,2\n")
    assert np.isnan(cal.read_trials(no_speed)["speed_m_s"]).all()
    wrong = write(tmp_path, "b.csv", "twist [cm],end_distance [m],fragments\n0.5,0.2,2\n")
    with pytest.raises(ParameterError, match=r"column 'twist \[cm\]' must have units of dimensionless"):
        cal.read_trials(wrong)
    fractional = write(tmp_path, "c.csv", "twist [deg],end_distance [cm],fragments\n0,17,2.5\n")
    with pytest.raises(ParameterError, match="fragments"):
        cal.read_trials(fractional)
    too_far = write(tmp_path, "d.csv", "twist [deg],end_distance [cm],fragments\n0,25,2\n")
    with pytest.raises(ParameterError, match="end_distance must be in"):
        cal.import_trials(too_far, rb.spaghetti())


def test_example_bench_files_calibrate_spaghetti():
    radius = cal.radius_from_csv(DATA / "calipers.csv")
    rho = cal.density_from_csv(DATA / "weighing.csv", radius)
    e = cal.buckling_from_csv(DATA / "buckling.csv", radius)
    mu = cal.pendulum_from_csv(DATA / "pendulum.csv", 2.0e-6, radius, inertia_stderr=0.05e-6)
    decay = cal.decay_from_csv(DATA / "pendulum_decay.csv")
    b = cal.twist_damping_from_pendulum(decay, 2.0e-6, rho, radius, 0.20)
    result = cal.calibrate_material(0.24, radius, rho, e, mu, twist_damping=b)
    m = result.material
    assert 0.65e-3 < m.radius < 0.75e-3 and 1400 < m.density < 1600
    assert 3.3e9 < m.youngs_modulus < 4.3e9 and 1.3e9 < m.shear_modulus < 1.7e9
    assert 0.2 < m.poisson_ratio < 0.45 and 1e4 < m.twist_damping < 2.5e4
    trials = cal.read_trials(DATA / "trials.csv")
    assert len(trials) >= 12 and trials["twist_rad"].max() == pytest.approx(2 * math.pi)
