"""Weibull strength: the weakest-link size effect and the maximum-likelihood fit, against closed forms."""

import math

import numpy as np
import pytest
from scipy import stats

import rodbreak as rb
from rodbreak.model.strength import (failure_probability, fit_weibull, joint_segment_lengths,
                                     size_effect_scale, weibull_strengths)

M, SCALE, L0 = 6.0, 20e6, 0.24


@pytest.mark.parametrize("n_elements", [50, 400])
def test_a_rod_is_as_strong_as_its_weakest_joint_on_every_mesh(n_elements):
    # per-joint strengths with the size effect: the rod's minimum is Weibull(m, sigma0 (L / L0)^(-1/m))
    rod = rb.Rod.straight(rb.spaghetti(), n_elements)
    cells = joint_segment_lengths(rod.rest_lengths, rod.link_on)
    assert cells.sum() == pytest.approx(rod.material.length, rel=1e-12)
    rng = np.random.default_rng(7)
    weakest = np.array([weibull_strengths(cells, SCALE, M, 0.05, rng).min() for _ in range(3000)])
    scale = float(size_effect_scale(SCALE, M, rod.material.length, 0.05))
    assert stats.kstest(weakest, stats.weibull_min(M, scale=scale).cdf).pvalue > 0.01
    assert stats.kstest(weakest, stats.weibull_min(M, scale=1.05 * scale).cdf).pvalue < 1e-6


def test_size_effect_and_failure_probability():
    # strength of a segment of length l scales as l^(-1/m); P(sigma; l) = 1 - exp(-(l/L0)(sigma/sigma0)^m)
    rng = np.random.default_rng(3)
    for length in (0.01, 0.24):
        x = weibull_strengths(np.full(20000, length), SCALE, M, L0, rng)
        median = SCALE * (length / L0) ** (-1 / M) * math.log(2) ** (1 / M)
        assert np.median(x) == pytest.approx(median, rel=0.01)
        assert np.mean(x <= median) == pytest.approx(float(failure_probability(median, SCALE, M, length, L0)), abs=0.01)
    assert float(failure_probability(SCALE, SCALE, M, L0, L0)) == pytest.approx(1 - math.exp(-1), rel=1e-12)


def test_fit_recovers_modulus_and_scale_with_fisher_errors():
    rng = np.random.default_rng(11)
    n = 400
    fit = fit_weibull(SCALE * rng.weibull(M, n), reference_length=L0)
    m, s = fit.modulus, fit.scale
    assert abs(m.nominal_value - M) < 3 * m.std_dev and abs(s.nominal_value - SCALE) < 3 * s.std_dev
    # the inverse Fisher information of the two-parameter Weibull: var m = 0.608 m^2 / n,
    # var sigma0 = 1.109 sigma0^2 / (n m^2)
    assert m.std_dev == pytest.approx(math.sqrt(0.608 / n) * m.nominal_value, rel=0.02)
    assert s.std_dev == pytest.approx(math.sqrt(1.109 / n) * s.nominal_value / m.nominal_value, rel=0.02)


def test_fit_with_lengths_recovers_the_size_effect():
    rng = np.random.default_rng(5)
    lengths = rng.choice([0.01, 0.05, 0.24], 600)
    fit = fit_weibull(weibull_strengths(lengths, SCALE, M, 0.05, rng), lengths, reference_length=0.05)
    assert abs(fit.modulus.nominal_value - M) < 3 * fit.modulus.std_dev
    assert abs(fit.scale.nominal_value - SCALE) < 3 * fit.scale.std_dev
    with pytest.raises(rb.ParameterError, match="strengths must be"):
        fit_weibull([1.0, -2.0, 3.0])
