"""The rod-model seam: the state declared once, the compiled loop assembled per rod model and criteria
table, and a rod model and a criterion defined here (outside the package) running through it."""

import dataclasses
import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers import cascade
from rodbreak.model import fracture
from rodbreak.rods.der import kernels
from rodbreak.output.io.hdf5 import ROD_ARRAYS
from rodbreak.model import criteria
from rodbreak.rods import RodModel, register_rod_model, rod_model, rod_models
from rodbreak.rods.der.model import DiscreteElasticRod
from rodbreak.rods.der.state import STATE
from rodbreak.solvers import compiled, driver

MAT = rb.spaghetti()


def test_the_rod_state_is_declared_once_and_everything_takes_it_from_there():
    rod = rb.Rod.straight(MAT, 6)
    assert [f.name for f in dataclasses.fields(rod)] == ["material", *STATE.names()]
    assert ROD_ARRAYS == STATE.names(stored=True)
    assert "curvature_binormal" not in ROD_ARRAYS and "curvature_binormal" in STATE.names(derived=True)
    STATE.check({name: getattr(rod, name) for name in STATE.names()}, rod.n_vertices)
    for container, cls in (("geometry", kernels.Geometry), ("motion", kernels.Inertia)):
        kernel_names = [f.kernel for f in STATE.in_container(container)]
        assert list(cls._fields[:len(kernel_names)]) == kernel_names
    geo = rod.geometry()
    for f in STATE.in_container("geometry"):
        assert getattr(geo, f.kernel) is getattr(rod, f.name)  # the rod's own arrays, not copies
    with pytest.raises(rb.ParameterError, match=r"^twist must be a f8 array of shape \(6,\) for 7 vertices"):
        STATE.check({"twist": np.zeros(5)}, 7)


def test_each_model_and_criteria_table_gets_a_loop_of_its_own_with_a_stable_tag():
    der = rod_model()
    assert rod_model("kirchhoff") is der and "kirchhoff" in rod_models()
    tag = compiled.loop_tag(der)
    assert tag == compiled.loop_tag(der) and tag.startswith("kirchhoff_")
    assert der.compiled() is der.compiled()
    assert der.compiled().__name__ in __import__("sys").modules  # numba rebuilds cached code through it
    with pytest.raises(rb.ParameterError, match=r"^rod_model must be one of \['kirchhoff'.*got 'timoshenko'"):
        rod_model("timoshenko")


class TwinRodModel(DiscreteElasticRod):
    """The discrete elastic rod under another name: its own compiled loop, the same physics."""

    name = "twin_of_der"


class TwinRod(rb.Rod):
    """A Rod of the twin model."""

    rod_model_name = "twin_of_der"


def test_a_rod_model_registered_outside_the_package_runs_through_simulate_and_cascades():
    twin = register_rod_model(TwinRodModel())
    assert isinstance(twin, RodModel) and rod_model("twin_of_der") is twin
    assert twin.compiled() is not rod_model().compiled()
    assert compiled.loop_tag(twin) != compiled.loop_tag(rod_model())
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=30)
    rod = TwinRod(**{f.name: getattr(eq.rod, f.name) for f in dataclasses.fields(eq.rod) if f.init})
    rod.update_frames()
    assert rod.model is twin
    ours = rb.simulate(rod, eq.boundary, n_steps=400, dt=1e-6, sample_interval=1e-4)
    theirs = rb.simulate(eq.rod, eq.boundary, n_steps=400, dt=1e-6, sample_interval=1e-4)
    np.testing.assert_array_equal(ours.positions, theirs.positions)
    np.testing.assert_array_equal(ours.energies, theirs.energies)
    assert type(ours.final) is TwinRod
    with pytest.raises(rb.ParameterError, match="is registered already"):
        register_rod_model(type("Other", (DiscreteElasticRod,), {"name": "twin_of_der"})())


def max_shear_stress_squared(kappa2, tw, E, mu, r):
    """A criterion defined here: bending as Eq. 2, the whole torsional shear (sigma = mu r tw in pure
    torsion), sigma^2 = E^2 r^2 kappa^2 / 4 + mu^2 r^2 tw^2 [Pa^2]."""
    return r * r * (0.25 * E * E * kappa2 + mu * mu * tw * tw)


MAX_SHEAR = criteria.Criterion("max_shear_here", max_shear_stress_squared, 1.0, None, "shear-weighted stress σ",
                               "test criterion", "σ² = E² r² κ² / 4 + μ² r² θ'²")


@pytest.fixture
def max_shear():
    """The test criterion registered for one test, then removed (the table as before)."""
    criteria.register_criterion(MAX_SHEAR)
    yield MAX_SHEAR
    criteria.unregister_criterion(MAX_SHEAR.name)


def test_a_criterion_registered_outside_the_package_is_compiled_into_the_loop(max_shear):
    code = fracture.criterion_code("max_shear_here")
    assert code == 3 and fracture.CRITERIA["max_shear_here"] == 3 and list(fracture.CRITERIA)[:3] == [
        "paper", "von_mises", "principal"]
    E, mu, r = MAT.youngs_modulus, MAT.shear_modulus, MAT.radius
    kappa, tw = np.array([3.0, 10.0, 0.0]), np.array([0.0, 20.0, 40.0])
    np.testing.assert_allclose(fracture.stress_profile(kappa, tw, MAT, "max_shear_here"),
                               r * np.sqrt(E ** 2 * kappa ** 2 / 4 + mu ** 2 * tw ** 2), rtol=1e-14)
    # its inverse, solved numerically (it has no closed form in the table), against the closed form
    sigma_c = 1.9e7
    tw_yield = fracture.yield_twist_density(sigma_c, MAT, "max_shear_here")
    assert tw_yield == pytest.approx(sigma_c / (mu * r), rel=1e-15)
    for share in (0.0, 0.5, 0.99):
        expected = 2.0 * math.sqrt(sigma_c ** 2 - (mu * r * share * tw_yield) ** 2) / (E * r)
        assert fracture.critical_curvature(sigma_c, share * tw_yield, MAT, "max_shear_here") == pytest.approx(
            expected, rel=1e-12)
    # the compiled rule picks the joint this criterion overstresses most, not the one the paper's would
    geo = rb.Rod.straight(MAT, 4).geometry()  # joints 1..3, l = lbar_{i-1} + lbar_i = 0.12 m
    density = 12.0  # [rad/m] at joint 2 (and -12 at joint 3)
    bending = 1.7 * mu * density / E  # [1/m] at joint 1: E k / 2 = 0.85 mu tw, between the two criteria
    geo.kb[1, 0] = 0.5 * 0.12 * bending
    geo.theta[2] = 0.5 * 0.12 * density
    candidate = np.array([False, True, True, False, False])
    picks = {}
    for name in ("paper", "max_shear_here"):
        rule = kernels.fracture_rule(candidate, np.ones(5), fracture.criterion_code(name), MAT, np.zeros((5, 1)),
                                     np.zeros(5), np.array([0, -1], dtype=np.int64))
        picks[name] = rod_model().compiled().find_fracture(rule, geo)
    assert picks["paper"][0] == 1 and picks["max_shear_here"][0] == 2
    assert picks["max_shear_here"][1] == pytest.approx(r * mu * density, rel=1e-13)
    assert picks["paper"][1] == pytest.approx(0.5 * r * E * bending, rel=1e-13)
    with pytest.raises(rb.ParameterError, match="registered already"):
        criteria.register_criterion(criteria.Criterion("max_shear_here", max_shear_stress_squared, 2.0, None,
                                                       "x", "y", "z"))
    with pytest.raises(rb.ParameterError, match="one of the paper's"):
        criteria.unregister_criterion("paper")


def test_the_driver_samples_one_way():
    assert driver.sample_steps(1e-6, 5000, None) == 1
    assert driver.sample_steps(1e-6, 5000, "auto") == 50
    assert driver.sample_steps(1e-6, 5000, 1e-5) == 10
    assert driver.sample_steps(1e-6, 5000, 1e-7) == 1
    with pytest.raises(rb.ParameterError, match="sample_interval must be a time > 0 s, 'auto' or None"):
        driver.sample_steps(1e-6, 5000, "often")
    with pytest.raises(rb.ParameterError, match="sample_interval must be > 0 s"):
        driver.sample_steps(1e-6, 5000, -1.0)
    eq = rb.equilibrium(MAT, 0.18, 0.0, n_elements=20)
    dense = cascade.run_cascade(eq.rod, eq.boundary, "replay", 0.036, dt=1e-6, fracture_model="paper",
                                duration=5e-5, sample_interval=None)
    assert np.allclose(np.diff(dense.times), 1e-6)


def test_what_needs_a_models_own_fracture_point_refuses_a_model_without_statics():
    cosserat = rod_model("cosserat")
    assert rod_model().has_statics and not cosserat.has_statics
    with pytest.raises(rb.ParameterError, match=r"^rod_model 'cosserat' has no statics of its own yet, and the quench"):
        rb.Quench(MAT, speed=1e-3, cascade={"rod_model": "cosserat"}).plan()
    with pytest.raises(rb.ParameterError, match=r"^rod_model 'cosserat' has no statics .* strength disorder"):
        rb.predict(MAT, 0.0, strength_disorder=0.02, seed=1, rod_model="cosserat")
