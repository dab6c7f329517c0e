"""Axial impact: the state before buckling against its closed forms."""

import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.model import theory
from rodbreak.experiments.impact import Impact, default_duration, impact_resolution
from rodbreak.model.fracture import fracture_model

MAT = rb.spaghetti()


@pytest.mark.parametrize("drive, speed", [("struck", 10.0), ("both", 4.0)])
def test_impact_wave_carries_sqrt_E_rho_V_at_the_axial_wave_speed(drive, speed):
    # a perfectly straight rod does not buckle: a compression wave of stress sqrt(E rho) V (struck)
    # or sqrt(E rho) V / 2 from each driven end runs in at c = sqrt(E / rho)
    c = MAT.axial_wave_speed
    t_end = 0.3 * MAT.length / c
    r = Impact(MAT, speed, drive=drive, imperfection=0.0, critical_stress=1e12, n_elements=400,
               duration=t_end, fracture_model="paper", sample_interval=t_end / 4).run()
    s = r.arc_length
    strain = np.linalg.norm(np.diff(r.positions[-1], axis=0), axis=1) / np.diff(s) - 1.0
    mid = 0.5 * (s[1:] + s[:-1])
    front = c * r.times[-1]
    behind, ahead = mid < 0.8 * front, (mid > 1.2 * front) & (mid < MAT.length - 1.2 * front)
    expected = float(theory.impact_stress(MAT, speed)) * (1.0 if drive == "struck" else 0.5)
    assert -MAT.youngs_modulus * strain[behind].mean() == pytest.approx(expected, rel=2e-3)
    assert np.max(np.abs(strain[ahead])) < 1e-6 * expected / MAT.youngs_modulus
    assert r.n_fragments == 1


def test_impact_resolution_resolves_the_buckling_wavelength():
    model = fracture_model("dynamic")
    for speed in (1.0, 100.0):
        n, dt = impact_resolution(MAT, speed, 0.002, "auto", None, model)
        wavelength = float(theory.buckling_wavelength(MAT, theory.impact_load(MAT, speed)))
        assert MAT.length / n <= wavelength / 10 and n % 2 == 0
        assert dt <= MAT.stable_time_step(MAT.length / n)
    # the wavelength of the fastest-growing mode and its rate, from the dispersion relation
    load = float(theory.impact_load(MAT, 30.0))
    k = np.linspace(1.0, 2000.0, 200001)
    rate2 = (load * k ** 2 - MAT.bending_stiffness * k ** 4) / MAT.mass_per_length
    assert 2 * math.pi / k[np.argmax(rate2)] == pytest.approx(float(theory.buckling_wavelength(MAT, load)), rel=1e-4)
    assert math.sqrt(rate2.max()) == pytest.approx(float(theory.buckling_growth_rate(MAT, load)), rel=1e-6)
    assert default_duration(MAT, 30.0) > 2 * MAT.length / MAT.axial_wave_speed


def test_impact_refuses_speeds_past_a_tenth_of_the_wave_speed():
    with pytest.raises(rb.ParameterError, match="speed must be in"):
        Impact(MAT, 0.2 * MAT.axial_wave_speed).run()
    with pytest.raises(rb.ParameterError, match="drive must be one of"):
        Impact(MAT, 10.0, drive="sideways").run()


def test_measured_buckling_wavelength_follows_gladden_and_converges():
    # the wavelength the dynamics picks out of a white straightness error, measured at the first
    # crack, is the fastest-growing one of theory, ~ V^(-1/2), and the same on two meshes
    from rodbreak.experiments.impact import measured_buckling_wavelength

    measured = {}
    for speed, duration in ((30.0, 200e-6), (100.0, 55e-6)):
        theory_wavelength = float(theory.buckling_wavelength(MAT, theory.impact_load(MAT, speed)))
        runs = [Impact(MAT, speed, min_fragment_length=4e-3, seed=0, n_elements=n, duration=duration).run()
                for n in (600, 1200)]
        coarse, fine = (measured_buckling_wavelength(r) for r in runs)
        assert coarse == pytest.approx(fine, rel=0.01)
        assert fine == pytest.approx(theory_wavelength, rel=0.1)
        assert runs[0].events[0].time == pytest.approx(runs[1].events[0].time, rel=0.01)
        measured[speed] = fine
    exponent = math.log(measured[100.0] / measured[30.0]) / math.log(100.0 / 30.0)
    assert exponent == pytest.approx(-0.5, abs=0.1)


def test_impact_exponent_fits_the_per_speed_means_where_the_length_is_defined():
    import pandas as pd

    from rodbreak.experiments.impact import impact_exponent

    speeds = np.repeat([20.0, 40.0, 80.0], 2)
    wavelength = 0.1 * speeds ** -0.5 * np.tile([0.95, 1.05], 3)
    table = pd.DataFrame({"speed_m_s": np.append(speeds, 10.0), "n_fragments": [3] * 6 + [1],
                          "measured_buckling_wavelength_m": np.append(wavelength, np.nan)})
    fit = impact_exponent(table, "measured_buckling_wavelength_m")
    assert fit.exponent == pytest.approx(-0.5, abs=1e-9)   # the unbroken, unmeasured row is left out
    with pytest.raises(rb.ParameterError, match="needs broken runs at >= 3 speeds"):
        impact_exponent(table[table["speed_m_s"] != 80.0], "measured_buckling_wavelength_m")
    with pytest.raises(rb.ParameterError, match="length must be a column"):
        impact_exponent(table, "wavelength")
