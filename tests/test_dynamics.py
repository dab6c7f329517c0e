"""Dynamics of the discrete rod against conservation laws and closed-form wave physics."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers.dynamics import check_time_step, stable_time_step

UNDAMPED = rb.spaghetti(twist_damping=0.0)


def bent_rod(material, n_elements=50, tilt=0.4, total_twist=0.0):
    """A planar rod whose tangent angle is tilt cos(pi s / L) (edges at rest length, out of
    equilibrium), its twist angles rising linearly to total_twist."""
    s_mid = (np.arange(n_elements) + 0.5) * material.length / n_elements
    return rb.Rod.from_tangent_angles(material, tilt * np.cos(np.pi * s_mid / material.length),
                                      twist=total_twist * s_mid / material.length)


def hinged_twisted(twist):
    return (rb.Hinged("start", twist_angle=0.0), rb.Hinged("end", twist_angle=twist))


def test_undamped_energy_is_conserved():
    rod = bent_rod(UNDAMPED, total_twist=3.0)
    rod.positions[10:40, 2] += 1e-4 * np.sin(np.linspace(0, np.pi, 30))  # leave the plane
    rod.twist += 0.5 * np.sin(2 * np.pi * np.linspace(0, 1, rod.n_links))  # twist waves
    rod.update_frames()
    result = rb.simulate(rod, hinged_twisted(3.0), n_steps=10_000, dt=1e-6, sample_interval=1e-5)
    total = result.total_energy
    assert result.energy("kinetic").max() > 0.3 * total[0]  # it really moves
    assert result.energy("twist").max() > 1e-3 * total[0]
    assert np.max(np.abs(total - total[0])) / total[0] < 1e-3


def test_damped_energy_decreases_monotonically():
    # a twist-dominated state: the damping acts on twist only (paper Eq. 1b)
    rod = bent_rod(rb.spaghetti(), tilt=0.05, total_twist=3.0)
    rod.twist += 0.5 * np.sin(3 * np.pi * np.linspace(0, 1, rod.n_links))  # twist waves
    result = rb.simulate(rod, hinged_twisted(3.0), n_steps=6000, dt=1e-6, sample_interval=2e-5)
    total = result.total_energy
    assert np.all(np.diff(total) < 1e-9 * total[0])  # never increases (up to rounding)
    assert np.all(np.diff(total[:20]) < 0.0)  # and strictly decreases while twist waves ring
    assert total[-1] < 0.8 * total[0]
    # and what is lost is exactly the work of the damping torque
    balance = total + result.energy("dissipated")
    assert np.max(np.abs(balance - balance[0])) < 1e-3 * total[0]  # as undamped conservation


def _crossings(times, values):
    """Times at which values change sign, by linear interpolation."""
    idx = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
    return times[idx] - values[idx] * (times[idx + 1] - times[idx]) / (values[idx + 1] - values[idx])


@pytest.mark.parametrize("mode", [1, 2, 3, 4])
def test_bending_modes_of_a_pinned_rod(mode):
    mat = UNDAMPED
    n = 50
    rod = rb.Rod.straight(mat, n)
    s = rod.arc_length
    rod.positions[:, 1] = 1e-6 * np.sin(mode * np.pi * s / mat.length)
    rod.update_frames()
    omega = mat.bending_mode_frequency(mode)
    period = 2 * np.pi / omega
    dt = 2e-6
    result = rb.simulate(rod, (rb.Pinned("start"), rb.Pinned("end")), duration=1.3 * period,
                         dt=dt, sample_interval=dt * 5)
    probe = n // (2 * mode)  # an antinode
    t = _crossings(result.times, result.positions[:, probe, 1])
    assert len(t) >= 2
    measured = np.pi / np.mean(np.diff(t)) if len(t) > 2 else np.pi / (t[1] - t[0])
    assert abs(measured / omega - 1) < 0.015
    # and the phase of the first crossing (a quarter period) agrees too
    assert abs(t[0] / (period / 4) - 1) < 0.015


def test_fundamental_twist_mode_of_a_clamped_rod():
    mat = UNDAMPED
    n = 50
    rod = rb.Rod.straight(mat, n)
    s_mid = 0.5 * (rod.arc_length[1:] + rod.arc_length[:-1])
    rod.twist[:] = 0.01 * np.sin(np.pi * s_mid / mat.length)
    result = rb.simulate(rod, (rb.Clamped("start"), rb.Clamped("end")), duration=2.2e-3, dt=1e-6,
                         sample_interval=1e-6)
    t = _crossings(result.times, result.twist[:, n // 2])
    measured = np.pi / np.mean(np.diff(t))
    assert len(t) >= 6
    assert abs(measured / mat.twist_mode_frequency(1) - 1) < 0.005


def test_twist_front_travels_at_shear_wave_speed():
    # a uniformly twisted straight rod is released at one end: a zero-twist-stress front runs
    # in from the free end at c_theta = sqrt(mu / rho) (paper, text around Eq. 6)
    mat = UNDAMPED
    n = 240
    rod = rb.Rod.straight(mat, n)
    s = rod.arc_length
    s_mid = 0.5 * (s[1:] + s[:-1])
    density = 10.0  # rad/m
    rod.twist[:] = density * s_mid
    dt = 0.5 * stable_time_step(rod)
    result = rb.simulate(rod, (rb.Clamped("start", twist_angle=0.0), rb.Free("end")),
                         duration=1.8e-4, dt=dt, sample_interval=1e-5)
    fronts, times = [], []
    for k in range(2, len(result.times)):
        tw = result.twist_density[k, 1:-1]
        below = np.nonzero(tw < 0.5 * density)[0]
        if len(below) == 0:
            continue
        i = below[0]  # first vertex (from the start) past the front
        # interpolate the half-height crossing between vertices i and i+1 of s[1:-1]
        s_in = s[1:-1]
        frac = (tw[i - 1] - 0.5 * density) / (tw[i - 1] - tw[i])
        fronts.append(s_in[i - 1] + frac * (s_in[i] - s_in[i - 1]))
        times.append(result.times[k])
    speed = -np.polyfit(times, fronts, 1)[0]
    assert len(times) >= 10
    assert abs(speed / mat.twist_wave_speed - 1) < 0.03


def _twist_decay(b_factor):
    base = rb.spaghetti()
    mat = base.with_(twist_damping=b_factor * base.critical_twist_damping)
    n = 50
    rod = rb.Rod.straight(mat, n)
    s_mid = 0.5 * (rod.arc_length[1:] + rod.arc_length[:-1])
    rod.twist[:] = 0.01 * np.sin(np.pi * s_mid / mat.length)
    omega = mat.twist_mode_frequency(1)
    result = rb.simulate(rod, (rb.Clamped("start"), rb.Clamped("end")), duration=30 / omega,
                         dt=1e-6, sample_interval=1e-6)
    mid = result.twist[:, n // 2] / 0.01
    late = np.abs(mid[result.times * omega > 22])
    return mid.min(), late.max()


def test_critical_twist_damping():
    overshoot, late = _twist_decay(1.0)
    assert overshoot > -1e-4  # no overshoot at b = pi c_theta / L
    for factor in (0.8, 1.25):
        other_overshoot, other_late = _twist_decay(factor)
        assert other_late > 3 * late  # critical damping decays fastest among nearby b
    assert _twist_decay(0.8)[0] < -0.005  # while a lighter damping overshoots


def test_time_step_above_stability_limit_is_an_error():
    rod = rb.Rod.straight(rb.spaghetti(), 50)
    limit = stable_time_step(rod)
    assert 2.5e-6 < limit < 3.5e-6  # stretching waves across a 4.8 mm edge at sqrt(E/rho)
    check_time_step(rod, 1e-6)
    with pytest.raises(rb.ParameterError, match="dt must be <="):
        rb.simulate(rod, (), n_steps=10, dt=1.01 * limit)
    with pytest.raises(rb.ParameterError, match="dt"):
        rb.simulate(rod, (), n_steps=10, dt=-1e-6)


def test_blow_up_is_reported_with_step_and_remedy():
    rod = rb.Rod.straight(rb.spaghetti(), 50)
    rod.positions[25, 1] += 1e-3  # violent kink (edges strained 2 %)
    rod.velocities[25, 1] = 5e4  # and an absurd kick
    rod.update_frames()
    # dt is a third of the stability limit: the message names the strain and blames the state
    with pytest.raises(rb.SimulationError, match=r"step \d+ \(t = .*edge strain passed .*not the time step"):
        rb.simulate(rod, (), n_steps=2000, dt=1e-6, check_every=10)
    from rodbreak.rods.der import kernels
    from rodbreak.solvers.dynamics import blow_up_message, stable_time_step

    near = blow_up_message("cascade", kernels.STATUS_NONFINITE, 7, 7e-6, 0.95 * stable_time_step(rod), rod)
    assert "non-finite" in near and "use a smaller dt" in near


def test_moving_end_follows_its_velocity():
    rod = rb.Rod.straight(rb.spaghetti(), 20)
    rod.positions[:, 1] += 1e-4 * np.sin(np.pi * rod.arc_length / 0.24)
    rod.update_frames()
    v = -0.3
    result = rb.simulate(rod, (rb.Hinged("start"), rb.Hinged("end", velocity=(v, 0, 0))),
                         n_steps=1000, dt=1e-6)
    np.testing.assert_allclose(result.positions[:, -1, 0], 0.24 + v * result.times, atol=1e-12)
    np.testing.assert_allclose(result.positions[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(result.positions[:, [1, -2], 2], 0.0, atol=1e-15)


@pytest.mark.parametrize("kwargs, match", [
    (dict(length=0.0), "length"), (dict(radius=-1e-3), "radius"),
    (dict(youngs_modulus=0.0), "youngs_modulus"), (dict(poisson_ratio=0.6), "poisson_ratio"),
    (dict(poisson_ratio=-1.0), "poisson_ratio"), (dict(density=float("nan")), "density"),
    (dict(twist_damping=-1.0), "twist_damping")])
def test_bad_material_is_a_clear_error(kwargs, match):
    with pytest.raises(rb.ParameterError, match=match):
        rb.spaghetti(**kwargs)


def test_too_few_vertices_is_an_error():
    with pytest.raises(rb.ParameterError, match="n_elements"):
        rb.Rod.straight(rb.spaghetti(), 1)
    with pytest.raises(rb.ParameterError, match="shape"):
        rb.Rod.from_centerline(rb.spaghetti(), np.zeros((2, 2)))


def test_spaghetti_preset_values():
    mat = rb.spaghetti()
    assert mat.shear_modulus == pytest.approx(3.8e9 / 2.6)
    assert mat.area == pytest.approx(np.pi * 0.7e-3**2)
    assert mat.polar_moment == pytest.approx(2 * mat.second_moment)
    assert mat.twist_wave_speed == pytest.approx(np.sqrt(3.8e9 / 2.6 / 1500))
    assert mat.twist_damping / mat.critical_twist_damping == pytest.approx(1.3, abs=0.01)
    assert mat.bending_constant == pytest.approx(np.sqrt(3.8e9 * 0.7e-3**2 / 4 / 1500))


@pytest.mark.slow  # compiling the ensemble loops costs about 8 s (serial) and 16 s (threaded) cold
@pytest.mark.parametrize("threads", [False, True])
def test_an_ensemble_in_one_compiled_call_equals_its_rods_one_by_one(threads):
    from rodbreak.solvers.dynamics import simulate_many

    mat = rb.spaghetti()
    rods, boundaries = [], []
    for k in range(3):
        rod = rb.Rod.straight(mat, 30 + 10 * k)   # meshes may differ
        rod.positions[:, 1] = 0.01 * (1 + k) * np.sin(np.pi * rod.arc_length / mat.length)
        rod.update_frames()
        rods.append(rod)
        boundaries.append((rb.Hinged("start"), rb.Hinged("end", twist_angle=0.5 * k)))
    alone = [rb.simulate(rod, b, n_steps=700, dt=1e-6, sample_interval=5e-5) for rod, b in zip(rods, boundaries)]
    together = simulate_many(rods, boundaries=boundaries, n_steps=700, dt=1e-6, sample_interval=5e-5,
                             threads=threads)
    for a, b in zip(alone, together):
        assert np.array_equal(a.times, b.times) and np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.energies, b.energies) and np.array_equal(a.final.twist, b.final.twist)
    with pytest.raises(rb.ParameterError, match="one set of conditions per rod"):
        simulate_many(rods, boundaries=boundaries[:2], n_steps=10)
