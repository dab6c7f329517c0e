"""The experiments of the paper from a loaded equilibrium: replay a measured end distance at
fracture, predict it from sigma_c, with optional shape disorder relaxed before the fracture
test."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...model.fracture import FractureModel, critical_stress_value, fracture_candidates
from ...errors import ParameterError, require_nonnegative
from ...rods.base import rod_model
from ...rods.der.rod import Rod

from .result import CascadeResult
from .run import check_seed, check_strength_options, joint_strengths, run_cascade, uniform_strength


#: sine modes of the shape disorder (shortest wavelength 2 L / SHAPE_MODES, on every mesh)
SHAPE_MODES = 8

#: second seed word of the shape disorder's random stream (the strengths use the seed alone)
SHAPE_STREAM = 1

#: how closely a predicted first fracture puts a joint at its own strength: D is found to 2e-10 L
#: (statics.ROOT_XTOL), which moves the stress by about 4e-10 of itself, and the Newton solves (a
#: shape disorder's relaxation among them) leave it uncertain by about 1e-9; the cascade starts
#: with that joint's strength this fraction below the drawn one so that it breaks at t = 0
FRACTURE_POINT_TOLERANCE = 1e-8


def shape_imperfection(rod: Rod, amplitude: float, rng: np.random.Generator,
                       n_modes: int = SHAPE_MODES) -> np.ndarray:
    """A smooth random displacement (M, 3) [m] normal to the centre line, the same field on every
    mesh for one seed: sum over k = 1..n_modes of sin(k pi s / L) (a_k n_1 + b_k n_2), with
    a_k, b_k normal of variance amplitude^2 / n_modes (RMS displacement = amplitude); n_2 is the
    lab z axis made normal to the vertex tangent, n_1 = t x n_2."""
    s = rod.arc_length / rod.material.length
    coefficients = rng.standard_normal((2, n_modes)) * (amplitude / math.sqrt(n_modes))
    shapes = np.sin(np.pi * np.outer(s, np.arange(1, n_modes + 1)))   # (M, n_modes)
    edges = rod.positions[1:] - rod.positions[:-1]
    edges /= np.linalg.norm(edges, axis=1)[:, None]
    tangent = np.zeros_like(rod.positions)   # at a vertex: the bisector of its edges' tangents
    tangent[:-1] += edges
    tangent[1:] += edges
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    normal_2 = np.array([0.0, 0.0, 1.0]) - tangent[:, 2:3] * tangent
    weak = np.linalg.norm(normal_2, axis=1) < 0.1            # tangent nearly along z
    normal_2[weak] = np.array([1.0, 0.0, 0.0]) - tangent[weak, 0:1] * tangent[weak]
    normal_2 /= np.linalg.norm(normal_2, axis=1)[:, None]
    normal_1 = np.cross(tangent, normal_2)
    return (shapes @ coefficients[0])[:, None] * normal_1 + (shapes @ coefficients[1])[:, None] * normal_2


def imperfect_equilibrium(eq, amplitude: float, seed: int | None):
    """Shape disorder: eq's shape moved by shape_imperfection(amplitude [m]) and relaxed to
    equilibrium at the same end distance and twist before the fracture test (statics.relaxed);
    returns (the relaxed Equilibrium, settings: shape_disorder [m], shape_relaxation = the largest
    distance [m] of the relaxed centre line from eq's). A naturally straight rod keeps no memory
    of a shape change, so shape_relaxation is ~0 unless the disorder selected another branch."""
    from ..statics import relaxed

    amplitude = require_nonnegative("shape_disorder", amplitude, "m")
    if amplitude == 0.0:
        return eq, {"shape_disorder": 0.0, "shape_relaxation": 0.0}
    rng = np.random.default_rng(None if seed is None else [check_seed(seed), SHAPE_STREAM])
    moved = relaxed(eq, shape_imperfection(eq.rod, amplitude, rng))
    distance = float(np.max(np.linalg.norm(moved.positions - eq.positions, axis=1)))
    return moved, {"shape_disorder": amplitude, "shape_relaxation": distance}


def check_run_size(res, options: dict, material, fracture_model=None, min_fragment_length: float = 0.0):
    """The plan of a cascade at resolution res with run_cascade's options (resources.options_plan),
    checked before any statics (resources.check_plan: the fracture model's times against the
    duration, memory, steps and wall time), and the seed."""
    from ..resources import check_plan, options_plan

    check_seed(options.get("seed"))
    return check_plan(options_plan(material, res, options, fracture_model, min_fragment_length))


def min_fragment_length_of(material, min_fragment_length: float | None) -> float:
    """lambda [m]: the argument, else the material's min_fragment_length."""
    if min_fragment_length is None:
        if material.min_fragment_length is None:
            raise ParameterError("min_fragment_length must be given (>= 0 m): the material has none")
        return material.min_fragment_length
    return min_fragment_length


def replay(material, end_distance: float, twist: float = 0.0, *,
           min_fragment_length: float | None = None, n_elements: "int | str" = "auto",
           criterion: str = "paper", fracture_model: "str | FractureModel | None" = None,
           dt: float | None = None, shape_disorder: float = 0.0, ladders=None,
           **options) -> CascadeResult:
    """Replay an experiment: the rod twisted by Tw [rad] broke at end distance D [m]; its
    equilibrium there is on the point of fracture (sigma_c = its peak stress, the paper's
    simulations). n_elements and dt default to a converged resolution (the rod model's resolve);
    shape_disorder [m] moves the equilibrium and relaxes it again (imperfect_equilibrium);
    ladders: a statics.LoadingLadders to reuse loading steps from (same result, faster over
    many points); options go to run_cascade (duration, seed, strength_disorder, ...)."""
    from ..statics import check_twist_below_yield, loaded_equilibrium

    lam = min_fragment_length_of(material, min_fragment_length)
    res = rod_model(options.get("rod_model")).resolve(material, lam, n_elements, dt, fracture_model)
    check_run_size(res, options, material, fracture_model, lam)
    check_strength_options(options.get("strength_disorder", 0.0), options.get("weibull_modulus"))
    if material.critical_stress is not None:  # a twist past torsional yield breaks the rod unbent
        check_twist_below_yield(material, twist, material.critical_stress, criterion)
    eq = loaded_equilibrium(material, end_distance, twist, n_elements=res.n_elements, criterion=criterion,
                            ladders=ladders)
    eq, shape = imperfect_equilibrium(eq, shape_disorder, options.get("seed"))
    result = run_cascade(eq.rod, eq.boundary, "replay", lam, criterion=criterion, dt=res.dt,
                         fracture_model=fracture_model, **options)
    return replace(result, settings=replace(
        result.settings, end_distance=eq.end_distance, twist=twist, mode="replay", protocol="twist", **shape,
        converged_n_elements=res.auto_n_elements))


def predict(material, twist: float = 0.0, *, critical_stress: float | None = None,
            min_fragment_length: float | None = None, n_elements: "int | str" = "auto",
            criterion: str = "paper", fracture_model: "str | FractureModel | None" = None,
            dt: float | None = None, shape_disorder: float = 0.0, ladders=None,
            **options) -> CascadeResult:
    """Predict an experiment: twist by Tw [rad], bend quasi-statically until the peak stress
    reaches sigma_c [Pa] (default the material's critical_stress), then the cascade; n_elements
    and dt default to a converged resolution (the rod model's resolve); shape_disorder and ladders
    as in replay. With strength_disorder or weibull_modulus (options) the joints' strengths are
    drawn first at the scale sigma_c (never rescaled; the result reports sigma_c as given), and
    the rod breaks where the stress first reaches a joint's own strength (weakest_link_fracture)."""
    from ..statics import fracture_end_distance

    lam = min_fragment_length_of(material, min_fragment_length)
    res = rod_model(options.get("rod_model")).resolve(material, lam, n_elements, dt, fracture_model)
    check_run_size(res, options, material, fracture_model, lam)
    disorder, modulus = check_strength_options(options.get("strength_disorder", 0.0),
                                               options.get("weibull_modulus"))
    if not uniform_strength(disorder, modulus):
        rod_model(options.get("rod_model")).require_statics(
            "a prediction with strength disorder (the weakest link's fracture point)")
        sigma_c = critical_stress_value(critical_stress, material)
        strengths, end_distance, eq = weakest_link_fracture(
            material, sigma_c, twist, lam, res.n_elements, disorder, modulus, options.get("seed"),
            criterion=criterion, ladders=ladders)
        eq, shape = imperfect_equilibrium(eq, shape_disorder, options.get("seed"))
        result = run_cascade(eq.rod, eq.boundary, sigma_c, lam, criterion=criterion, dt=res.dt,
                             fracture_model=fracture_model, strengths=at_fracture(eq, strengths, lam),
                             **options)
        return replace(result, settings=replace(
            result.settings, end_distance=end_distance, twist=twist, mode="predict", protocol="twist", **shape,
            converged_n_elements=res.auto_n_elements))
    end_distance, eq = fracture_end_distance(material, critical_stress, twist, criterion=criterion,
                                             n_elements=res.n_elements, ladders=ladders)
    eq, shape = imperfect_equilibrium(eq, shape_disorder, options.get("seed"))
    result = run_cascade(eq.rod, eq.boundary, "replay", lam, criterion=criterion, dt=res.dt,
                         fracture_model=fracture_model, **options)
    return replace(result, settings=replace(
        result.settings, end_distance=end_distance, twist=twist, mode="predict", protocol="twist", **shape,
        converged_n_elements=res.auto_n_elements))


def weakest_link_fracture(material, sigma_c: float, twist: float, min_fragment_length: float,
                          n_elements: int, strength_disorder: float = 0.0,
                          weibull_modulus: float | None = None, seed: int | None = None, *,
                          criterion: str = "paper", ladders=None):
    """The first fracture of a rod whose joints have their own strengths: (strengths (M,) [Pa] to run
    the cascade with, D [m], Equilibrium there). The strengths are drawn at the scale sigma_c [Pa]
    on the mesh of n_elements as run_cascade draws them for this seed (joint_strengths), and the
    rod is loaded at twist Tw [rad] along the canonical loading path until the stress first reaches
    the own strength of a joint allowed to break (fracture_candidates with lambda [m]): max_i
    stress_i / strength_i = 1 (statics.fracture_end_distance with strengths)."""
    from ..statics import fracture_end_distance

    straight = Rod.straight(material, n_elements)
    strengths = joint_strengths(straight, sigma_c, strength_disorder, weibull_modulus, seed)
    breakable = fracture_candidates(straight, min_fragment_length)
    if not np.any(breakable):
        raise ParameterError(f"min_fragment_length must be < L / 2 = {material.length / 2:g} m for the rod to "
                             f"break at all, got {min_fragment_length:g} m")
    end_distance, eq = fracture_end_distance(material, sigma_c, twist, criterion=criterion, n_elements=n_elements,
                                             ladders=ladders, strengths=np.where(breakable, strengths, np.inf))
    return strengths, end_distance, eq


def at_fracture(eq, strengths: np.ndarray, min_fragment_length: float) -> np.ndarray:
    """The strengths (M,) [Pa] to start a cascade with from eq, the predicted first fracture:
    FRACTURE_POINT_TOLERANCE below the drawn ones, so that the joint at its strength breaks at t = 0;
    ParameterError where no joint allowed to break is within that tolerance of its strength (a
    shape disorder that relaxed onto another, less loaded branch)."""
    ok = fracture_candidates(eq.rod, min_fragment_length)
    load = float(np.max(np.where(ok, eq.stress / strengths, 0.0)))
    if load < 1.0 - FRACTURE_POINT_TOLERANCE:
        raise ParameterError(
            f"shape_disorder (--shape-disorder) moved the rod onto another branch at D = {eq.end_distance:.6g} m "
            f"where its most loaded joint is at {load:.6g} of its strength, off the predicted first fracture; "
            "use a smaller shape disorder or another seed")
    return strengths * (1.0 - FRACTURE_POINT_TOLERANCE)
