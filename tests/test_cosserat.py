"""The Cosserat rod model (rods.cosserat) against closed forms: its forces are its energy's gradient,
its free motion keeps its energy, the pinned-pinned modes follow Timoshenko's frequency equation
(both branches), a cantilever's tip deflection has the bending and the shear term, and at large
slenderness it agrees with the discrete elastic rod; it runs through simulate and run_cascade."""

import math

import numpy as np
import pytest
from scipy.optimize import curve_fit
from scipy.spatial.transform import Rotation

import rodbreak as rb
from rodbreak.model.boundary import Clamped, Hinged, Pinned, assemble
from rodbreak.model.material import Material
from rodbreak.rods import rod_model, rod_models
from rodbreak.rods.cosserat import kernels
from rodbreak.rods.cosserat import model as cosserat
from rodbreak.rods.cosserat.rod import CosseratRod
from rodbreak.rods.der import kernels as der_kernels

ALPHA = 6.0 * 1.3 / (7.0 + 6.0 * 0.3)  # Timoshenko's circular-section shear coefficient at nu = 0.3


def stubby(slenderness: float, radius: float = 1e-3) -> Material:
    """A rod of spaghetti's E, rho, nu, of length slenderness times its radius."""
    return Material(length=slenderness * radius, radius=radius, density=1500.0, youngs_modulus=3.8e9,
                    poisson_ratio=0.3)


def timoshenko_pinned(material: Material, n: int) -> tuple[float, float]:
    """Both roots omega [rad/s] of the pinned-pinned Timoshenko frequency equation at k = n pi / L:
    (alpha G A k^2 - rho A w^2)(E I k^2 + alpha G A - rho I w^2) = (alpha G A k)^2 (Graff; Han,
    Benaroya & Wei 1999), a quadratic in w^2."""
    k = n * math.pi / material.length
    ra, ri = material.density * material.area, material.density * material.second_moment
    s, ei = ALPHA * material.shear_modulus * material.area, material.bending_stiffness
    a, b, c = ra * ri, -(ra * (ei * k * k + s) + ri * s * k * k), s * ei * k ** 4
    root = math.sqrt(b * b - 4.0 * a * c)
    return math.sqrt((-b - root) / (2.0 * a)), math.sqrt((-b + root) / (2.0 * a))


def fitted_frequencies(t: np.ndarray, y: np.ndarray, guesses) -> list[float]:
    """The angular frequencies [rad/s] of a sum of len(guesses) harmonics fitted (least squares) to
    y(t), each started at its guess."""
    y = y / np.max(np.abs(y))
    g = np.asarray(guesses, float)

    def harmonics(t, *p):
        return sum(p[3 * m] * np.cos(p[3 * m + 2] * g[m] * t) + p[3 * m + 1] * np.sin(p[3 * m + 2] * g[m] * t)
                   for m in range(len(g)))

    basis = np.stack([f(w * t) for w in g for f in (np.cos, np.sin)], axis=1)
    amplitude = np.linalg.lstsq(basis, y, rcond=None)[0]
    start = [v for m in range(len(g)) for v in (amplitude[2 * m], amplitude[2 * m + 1], 1.0)]
    p, _ = curve_fit(harmonics, t, y, p0=start, xtol=1e-12, ftol=1e-12, maxfev=20000)
    return [p[3 * m + 2] * g[m] for m in range(len(g))]


def test_the_model_is_registered_and_its_rod_says_so():
    assert "cosserat" in rod_models()
    rod = CosseratRod.straight(stubby(30), 10)
    assert rod.model is rod_model("cosserat") and rod.model.name == "cosserat"
    assert set(rod.model.state.names(derived=False)) == {f for f in vars(rod) if not f.startswith("_")} - {
        "material", "curvature_vector", "edge_lengths"}
    with pytest.raises(NotImplementedError, match="no statics yet"):
        rod.model.statics()


def test_the_containers_carry_the_schema_and_the_rods_arrays():
    rod = CosseratRod.straight(stubby(30), 8)
    geo, inr, const = rod.model.containers(rod)
    for f in rod.model.state.fields:
        if f.container:
            held = getattr(geo if f.container == "geometry" else inr, f.kernel)
            assert held is getattr(rod, f.name) and held.shape == f.shape(rod.n_vertices)
    assert const.shear[0] == pytest.approx(ALPHA * rod.material.shear_modulus * rod.material.area, rel=1e-15)
    assert inr.link_inertia[0, 2] == pytest.approx(2 * inr.link_inertia[0, 0], rel=1e-15)
    assert np.sum(rod.vertex_mass) == pytest.approx(rod.material.mass, rel=1e-14)


def test_the_stable_step_is_the_bound_derived_in_the_model():
    """h / c_E for short elements, r / sqrt(alpha) c_s (the rotary mode of one element) for long ones:
    the step falls like h, not h^2 (runs at 1.0 and 1.05 of it stay bounded, at 1.1-1.2 blow up)."""
    mat = rb.spaghetti()
    model = rod_model("cosserat")
    c_e = mat.axial_wave_speed
    fine, coarse = model.stability_limit(mat, 20000), model.stability_limit(mat, 20)
    assert fine == pytest.approx(mat.length / 20000 / c_e, rel=0.05)
    assert coarse == pytest.approx(mat.radius / (math.sqrt(ALPHA) * mat.twist_wave_speed), rel=0.35)
    assert model.stability_limit(mat, 2000) / model.stability_limit(mat, 4000) == pytest.approx(2.0, rel=0.03)
    resolution = model.resolve(mat, 0.03)
    assert resolution.dt == pytest.approx(0.8 * model.stability_limit(mat, resolution.n_elements), rel=1e-12)
    with pytest.raises(rb.ParameterError, match="dt must be <="):
        model.resolve(mat, 0.03, 400, dt=1e-6)


def _twisted_sheared_rod() -> CosseratRod:
    """A short rod, bent out of plane, twisted, its directors turned off the tangents at random."""
    mat = stubby(50)
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, mat.length, 7)
    rod = CosseratRod.from_centerline(mat, np.stack([s, 0.003 * np.sin(40 * s), 0.002 * np.cos(30 * s)], 1),
                                      twist=0.3 * rng.standard_normal(6))
    for j in range(rod.n_links):
        turn = Rotation.from_rotvec(0.05 * rng.standard_normal(3)).as_matrix()
        rod.d1[j], rod.d2[j], rod.d3[j] = turn @ rod.d1[j], turn @ rod.d2[j], turn @ rod.d3[j]
    rod.positions[3, 0] += 1e-4  # stretched
    rod.update_frames()
    return rod


def _energy(rod, bc):
    """(elastic energy [J], forces, couples) of the rod under the kernel Boundary bc."""
    force, torque, energy = np.zeros((rod.n_vertices, 3)), np.zeros((rod.n_links, 3)), np.zeros(6)
    kernels.internal_forces(rod.geometry(), kernels.constants(rod.material), bc, force, torque, energy)
    return float(energy[2:5].sum()), force, torque


def test_forces_and_couples_are_the_exact_gradient_of_the_energy():
    rod = _twisted_sheared_rod()
    bc = der_kernels.boundary(assemble(rod, [Pinned("start", twist_angle=0.2, axis=(0.0, 1.0, 1.0))]))
    _, force, torque = _energy(rod, bc)
    eps = 1e-7
    for i, k in [(0, 1), (2, 0), (3, 2), (6, 1)]:
        moved = []
        for sign in (1.0, -1.0):
            twin = rod.copy()
            twin.positions[i, k] += sign * eps
            twin.update_frames()
            moved.append(_energy(twin, bc)[0])
        assert -(moved[0] - moved[1]) / (2 * eps) == pytest.approx(force[i, k], rel=1e-6, abs=1e-9 * np.abs(force).max())
    for j, k in [(0, 0), (0, 2), (2, 1), (4, 2), (5, 0)]:
        turned = []
        for sign in (1.0, -1.0):
            twin = rod.copy()
            axis = sign * eps * (twin.d1[j], twin.d2[j], twin.d3[j])[k]
            turn = Rotation.from_rotvec(axis).as_matrix()
            twin.d1[j], twin.d2[j], twin.d3[j] = turn @ twin.d1[j], turn @ twin.d2[j], turn @ twin.d3[j]
            twin.update_frames()
            turned.append(_energy(twin, bc)[0])
        assert -(turned[0] - turned[1]) / (2 * eps) == pytest.approx(torque[j, k], rel=1e-6,
                                                                    abs=1e-9 * np.abs(torque).max())


def test_undamped_free_motion_keeps_its_energy():
    """Verlet's energy error is bounded and O(dt^2): below 1e-6 of the energy at dt = 1/50 of the
    limit over three periods of the lowest mode, four times smaller at half the step."""
    mat = stubby(20)
    rod = CosseratRod.straight(mat, 20)
    s = rod.arc_length
    mid = 0.5 * (s[:-1] + s[1:])
    rod.velocities[:, 1] = 0.01 * np.sin(math.pi * s / mat.length)
    rod.velocities[:, 2] = 0.005 * np.sin(2 * math.pi * s / mat.length)
    rod.angular_velocity[:, 2] = 5.0 * np.cos(math.pi * mid / mat.length)
    period = 2 * math.pi / timoshenko_pinned(mat, 1)[0]
    errors = []
    for fraction in (0.02, 0.01):
        dt = fraction * rod.model.stable_time_step(rod)
        run = rb.simulate(rod, [Pinned("start"), Pinned("end")], duration=3 * period, dt=dt, sample_interval=period / 20)
        total = run.energies[:, :5].sum(axis=1)
        assert run.energies[0, 0] > 0 and run.energies[0, 1] > 0
        errors.append(float(np.max(np.abs(total - total[0])) / total[0]))
    assert errors[0] < 1e-6
    assert errors[1] == pytest.approx(errors[0] / 4, rel=0.3)


def test_twist_damping_takes_what_it_reports():
    mat = stubby(20).with_(twist_damping=2e4)
    rod = CosseratRod.straight(mat, 20)
    rod.angular_velocity[:, 2] = 50.0 * np.cos(math.pi * (rod.arc_length[:-1] + 0.5 * mat.length / 20) / mat.length)
    run = rb.simulate(rod, (), n_steps=4000, dt=0.05 * rod.model.stable_time_step(rod), sample_interval=None)
    kept = run.energies[:, :5].sum(axis=1) + run.energies[:, 5]
    assert run.energies[-1, 5] > 0.5 * kept[0]
    assert np.max(np.abs(kept - kept[0])) < 1e-5 * kept[0]


def _pinned_modes(model: str, material: Material, n_elements: int, modes, dt_fraction: float, periods: float):
    """(times, modal amplitudes (S, len(modes))) of a free vibration of a pinned-pinned rod started
    from rest with displacement sum_n 1e-7 L sin(n pi s / L) / n (directors left along x, so both
    branches ring), each amplitude the projection of the displacement on its sine."""
    rod = (CosseratRod if model == "cosserat" else rb.Rod).straight(material, n_elements)
    s = rod.arc_length
    for n in modes:
        rod.positions[:, 1] += 1e-7 * material.length * np.sin(n * math.pi * s / material.length) / n
    rod.update_frames()
    dt = dt_fraction * rod.model.stable_time_step(rod)
    lowest = timoshenko_pinned(material, min(modes))[0]
    run = rb.simulate(rod, [Pinned("start"), Pinned("end")], duration=periods * 2 * math.pi / lowest, dt=dt,
                      sample_interval=20 * dt)
    shapes = np.stack([np.sin(n * math.pi * s / material.length) for n in modes], axis=1)
    return run.times, run.positions[:, :, 1] @ shapes


def test_pinned_pinned_modes_follow_timoshenko_on_both_branches():
    """L / r = 30, 200 elements: n = 1..8 on the flexural branch within 0.2 % (measured 0.002 % .. 0.11 %),
    the shear branch within 0.1 % (measured 0.02 %), where Euler-Bernoulli is off by 0.5 % .. 28 %."""
    mat = stubby(30)
    modes = range(1, 9)
    times, amplitudes = _pinned_modes("cosserat", mat, 200, modes, 0.4, 1.5)
    for m, n in enumerate(modes):
        flexural, shear = timoshenko_pinned(mat, n)
        low, high = fitted_frequencies(times, amplitudes[:, m], (flexural, shear))
        assert low == pytest.approx(flexural, rel=2e-3)
        assert high == pytest.approx(shear, rel=1e-3)
        euler = (n * math.pi / mat.length) ** 2 * mat.bending_constant
        assert abs(euler / flexural - 1) > 4 * abs(low / flexural - 1)
    from rodbreak.model import theory

    if hasattr(theory, "timoshenko_frequency"):  # the package's closed form agrees with this file's
        k = 3 * math.pi / mat.length
        assert theory.timoshenko_frequency(k, mat) == pytest.approx(timoshenko_pinned(mat, 3)[0], rel=1e-9)


def test_the_discrete_elastic_rod_misses_timoshenko_on_a_stubby_rod():
    """The same rod in the discrete elastic rod (Euler-Bernoulli): off by more than 5 % at n = 4 and
    20 % at n = 8, where the Cosserat rod is within 0.2 %."""
    mat = stubby(30)
    times, amplitudes = _pinned_modes("kirchhoff", mat, 100, (4, 8), 0.8, 1.0)
    for m, (n, gap) in enumerate(((4, 0.05), (8, 0.2))):
        flexural = timoshenko_pinned(mat, n)[0]
        (measured,) = fitted_frequencies(times, amplitudes[:, m], (flexural * 1.1,))
        assert measured / flexural - 1 > gap


@pytest.mark.parametrize("slenderness, n_elements", [(5, 40), (30, 40),
                                                     pytest.param(300, 20, marks=pytest.mark.slow)])
def test_cantilever_tip_deflection_has_the_bending_and_the_shear_term(slenderness, n_elements):
    """Clamped (the end element held) and loaded at the tip by P: relaxed to rest, the tip moves by
    P L_b^3 / 3EI + P L_s / (alpha G A), L_s = L - h the free length and L_b = L - h / 2 (the
    clamped element's joint takes half its Voronoi cell inside the clamp), within 0.1 % (measured
    0.015 %, 0.016 %, 0.066 %), and exactly (to rounding) the discrete beam's
    P h^3 (N-1) N (2N-1) / 6EI + P (N-1) h / (alpha G A)."""
    mat = stubby(slenderness)
    n, length, h = n_elements, mat.length, mat.length / n_elements
    rod = CosseratRod.straight(mat, n)
    load = np.zeros((n + 1, 3))
    tip = 1e-9 * mat.bending_stiffness / length ** 2
    load[-1, 1] = tip
    rest, kinetic = cosserat.relax(rod, [Clamped("start")], load, decades=12)
    ei, aga = mat.bending_stiffness, ALPHA * mat.shear_modulus * mat.area
    deflection = rest.positions[-1, 1]
    beam = tip * (length - h / 2) ** 3 / (3 * ei) + tip * (length - h) / aga
    discrete = tip * h ** 3 * (n - 1) * n * (2 * n - 1) / (6 * ei) + tip * (n - 1) * h / aga
    assert deflection == pytest.approx(beam, rel=1e-3)
    assert deflection == pytest.approx(discrete, rel=1e-9)
    shear_share = (tip * (length - h) / aga) / beam
    assert shear_share > (0.05 if slenderness == 5 else 1e-5)


def test_kirchhoff_limit_bending_modes_and_twist_waves_agree_with_the_discrete_elastic_rod():
    """L / r = 200, 100 elements, pinned ends: the ratio of the two models' bending modes n = 1, 3 is
    Timoshenko's over Euler-Bernoulli's to 5e-5 (the gap itself is 1.2e-4 and 1.1e-3), the lowest
    free twist modes agree to 5e-5 and sit at pi c_theta / L within 1e-4."""
    mat = stubby(200, radius=2e-4)
    frequencies = {}
    for model in ("cosserat", "kirchhoff"):
        rod = (CosseratRod if model == "cosserat" else rb.Rod).straight(mat, 100)
        s = rod.arc_length
        mid = 0.5 * (s[:-1] + s[1:])
        for n in (1, 3):
            rod.positions[:, 1] += 1e-7 * mat.length * np.sin(n * math.pi * s / mat.length)
        rod.update_frames()
        twist_shape = np.cos(math.pi * mid / mat.length)
        if model == "cosserat":
            rod.angular_velocity[:, 2] = 1.0 * twist_shape
        else:
            rod.twist_rate[:] = 1.0 * twist_shape
        dt = 0.8 * rod.model.stable_time_step(rod)
        lowest = mat.bending_mode_frequency(1)
        run = rb.simulate(rod, [Pinned("start"), Pinned("end")], duration=1.2 * 2 * math.pi / lowest, dt=dt,
                          sample_interval=2e-6)
        bend = run.positions[:, :, 1] @ np.stack([np.sin(n * math.pi * s / mat.length) for n in (1, 3)], axis=1)
        twist = run.twist @ twist_shape
        frequencies[model] = [fitted_frequencies(run.times, bend[:, m], (mat.bending_mode_frequency(n),))[0]
                              for m, n in enumerate((1, 3))]
        frequencies[model].append(fitted_frequencies(run.times, twist - twist.mean(), (mat.twist_mode_frequency(1),))[0])
    # the two rods differ by the physics Timoshenko adds (measured 1.21e-4 and 1.089e-3 against 1.213e-4
    # and 1.090e-3 from the closed forms), not by their discretisations
    ratio = np.array(frequencies["cosserat"]) / np.array(frequencies["kirchhoff"])
    for m, n in enumerate((1, 3)):
        physics = timoshenko_pinned(mat, n)[0] / mat.bending_mode_frequency(n)
        assert ratio[m] == pytest.approx(physics, abs=5e-5)
    assert ratio[2] == pytest.approx(1.0, abs=5e-5)  # measured 7e-6
    assert frequencies["cosserat"][2] == pytest.approx(mat.twist_mode_frequency(1), rel=1e-4)  # measured 3.8e-5


def test_an_opening_crack_releases_what_the_rod_loses():
    """Undamped, nothing frozen, the dynamic fracture model: the elastic and kinetic energy the rod
    loses over a cascade is the work its opening cracks released (measured 2.8e-5 of the energy)."""
    mat = rb.spaghetti(twist_damping=0.0)
    eq = rb.equilibrium(mat, 0.18, 0.0, n_elements=60)
    result = rb.run_cascade(CosseratRod.from_der(eq.rod), eq.boundary, "replay", 0.03, duration=6e-4,
                            freeze_fragments=False, sample_interval=1e-6, stop_when_done=False)
    total = result.energies[:, :5].sum(axis=1)
    released = sum(e.released_energy for e in result.events)
    assert len(result.events) >= 3 and released > 0.1 * (total[0] - total[-1])
    assert total[0] - total[-1] == pytest.approx(released, abs=2e-4 * total[0])


def test_a_der_rod_converts_with_its_shape_frames_and_motion():
    eq = rb.equilibrium(rb.spaghetti(), 0.18, 1.0, n_elements=40)
    der = eq.rod.copy()
    der.velocities[:, 2] = 0.01
    rod = CosseratRod.from_der(der)
    np.testing.assert_array_equal(rod.positions, der.positions)
    np.testing.assert_allclose(np.abs(rod.strains()[:, :2]).max(), 0.0, atol=1e-12)  # unsheared
    np.testing.assert_allclose(rod.curvature()[1:-1], der.curvature()[1:-1], rtol=1e-3)
    frame = np.stack([rod.d1, rod.d2, rod.d3], axis=1)
    np.testing.assert_allclose(frame @ np.transpose(frame, (0, 2, 1)), np.broadcast_to(np.eye(3), frame.shape),
                               atol=1e-12)
    np.testing.assert_allclose(rod.angular_velocity[:, 2], der.twist_rate)


def test_ends_hold_what_they_say():
    """Clamped: the end element keeps its directors; Hinged: it turns only about the stage axis; the
    stage's twist follows the stage (a turning stage drives the end element about d3)."""
    mat = stubby(40)
    rod = CosseratRod.straight(mat, 20)
    rod.velocities[:, 1] = 0.05 * np.sin(math.pi * rod.arc_length / mat.length)
    rod.velocities[:, 2] = 0.03 * np.sin(math.pi * rod.arc_length / mat.length)
    dt = 0.5 * rod.model.stable_time_step(rod)
    clamped = rb.simulate(rod, [Clamped("start", twist_rate=100.0), Pinned("end")], n_steps=3000, dt=dt)
    end = clamped.final
    assert np.allclose(end.d3[0], [1.0, 0.0, 0.0], atol=1e-12) and np.allclose(end.positions[:2], rod.positions[:2])
    turned = math.atan2(-end.d2[0, 2], end.d1[0, 2])  # angle of d1 from z about x
    assert turned == pytest.approx(100.0 * 3000 * dt, rel=0.05)
    hinged = rb.simulate(rod, [Hinged("start"), Hinged("end")], n_steps=3000, dt=dt).final
    assert abs(hinged.d3[0, 2]) < 1e-12 and abs(hinged.d3[0, 1]) > 1e-4  # turned about z only
    assert abs(hinged.d1[0] @ [0.0, 0.0, 1.0] - 1.0) < 1e-6  # the stage holds its twist


def test_a_bent_cosserat_rod_runs_through_simulate_and_breaks_in_a_cascade():
    eq = rb.equilibrium(rb.spaghetti(), 0.18, 0.0, n_elements=60)
    rod = CosseratRod.from_der(eq.rod)
    released = rb.simulate(rod, eq.boundary, duration=2e-5, dt=5e-8)
    assert type(released.final) is CosseratRod and released.positions.shape[1] == rod.n_vertices
    result = rb.run_cascade(rod, eq.boundary, "replay", 0.03, duration=1e-3)
    assert type(result.final) is CosseratRod and len(result.events) >= 3
    assert result.fragment_lengths.sum() == pytest.approx(rod.material.length, rel=1e-12)
    assert np.all(result.fragment_lengths >= 0.03 * (1 - 1e-9))
    assert result.settings.rod_model == "cosserat"
    assert 1.2 < result.C < 2.0
    assert np.isnan(result.twist).any()  # the cracks' gaps before they opened


def test_a_cosserat_cascade_is_stored_and_read_back_as_a_cosserat_rod(tmp_path):
    from rodbreak.output.io import hdf5

    eq = rb.equilibrium(rb.spaghetti(), 0.18, 0.0, n_elements=40)
    result = rb.run_cascade(CosseratRod.from_der(eq.rod), eq.boundary, "replay", 0.03, duration=2e-4)
    hdf5.save_trajectory(result, tmp_path / "c.h5")
    back = hdf5.load_trajectory(tmp_path / "c.h5")
    assert type(back.final) is CosseratRod and type(back.initial) is CosseratRod
    for name in rod_model("cosserat").state.names(stored=True):
        np.testing.assert_array_equal(getattr(back.final, name), getattr(result.final, name))


def test_adopting_a_discrete_elastic_rod_settles_its_shear_and_keeps_its_motion():
    """The converted equilibrium is out of balance by the shear the Cosserat rod takes (forces above
    1e-4 N, the bending forces are about 0.04 N); adopt brings the free nodes' forces below 1e-5 N and
    the couples below 1e-9 N m, the ends held still, and gives back the motion the rod had."""
    eq = rb.equilibrium(rb.spaghetti(), 0.18, 0.0, n_elements=100)
    der = eq.rod.copy()
    der.velocities[:, 2] = 1e-3
    adopted = rod_model("cosserat").adopt(der, eq.boundary)
    assert type(adopted) is CosseratRod
    np.testing.assert_array_equal(adopted.velocities, der.velocities)
    bc = assemble(adopted, eq.boundary)
    _, force, torque = _energy(adopted, der_kernels.boundary(bc))
    free = np.setdiff1d(np.arange(adopted.n_vertices), bc.con_vertex)
    _, force_before, _ = _energy(CosseratRod.from_der(der), der_kernels.boundary(bc))
    assert np.abs(force_before[free]).max() > 1e-4
    assert np.abs(force[free]).max() < 1e-5 and np.abs(torque[1:-1]).max() < 1e-9  # measured 3.4e-6 N
    np.testing.assert_allclose(adopted.positions[[0, -1]], der.positions[[0, -1]], atol=1e-15)

