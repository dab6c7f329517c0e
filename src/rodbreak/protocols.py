"""The experiments beyond a single twist-then-bend trial (cascade.replay, cascade.predict): the
quench, a frozen dataclass of its settings with a run() method (the sudden release and the axial
impact live in release.py and impact.py); and the sweep's unit of work, `run_point`, which turns
a flat dict of settings (protocol 'twist', 'quench' or 'impact') into a flat dict of results
through one parser, `point_spec`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .boundary import Hinged
from .cascade import CascadeResult, imperfect_equilibrium, predict, replay, run_cascade
from .cascade.experiments import weakest_link_fracture
from .cascade.run import CASCADE_WINDOW, check_strength_options, uniform_strength
from .fracture import FractureModel, critical_stress_value, fracture_model
from .release import Release, ReleaseResult
from .material import Material, ParameterError, preset, require_nonnegative, require_positive
from .resolution import parse_elements, resolve
from .resources import RunPlan, cascade_plan, check_plan, options_plan
from .theory import (REFERENCE_FRAGMENT_LENGTH, REFERENCE_SPEED, kinetic_to_bending_ratio,
                     quench_fragment_length)
from .statics import LoadingLadders, end_distance_derivative, equilibrium, fracture_end_distance


#: the quench's lead before the quasi-static fracture point, in fundamental bending periods (Quench)
LEAD_PERIODS = 0.02


@dataclass(frozen=True)
class Quench:
    """Move the ends together at relative speed `speed` [m/s] (each end at speed / 2) until the rod
    breaks at critical_stress [Pa] (default the material's), with the minimum fragment length
    lambda(v) = lambda0 (v / v0)^(-1/4) unless min_fragment_length is given.

    Switch criterion: the loading is quasi-static (equilibria) while inertia is negligible; the
    paper's estimate compares the kinetic energy density rho A v^2 / 2 with the elastic one
    EI kappa^2 (1e-3 against 1e-1 J/m even at 1 m/s). The real dynamics with moving ends starts
    `lead_periods` fundamental bending periods 2 pi / omega_1 before the quasi-static fracture
    point (with strength disorder or Weibull strengths: where the stress first reaches a joint's
    own strength, cascade.weakest_link_fracture, the cascade then run with those strengths), from
    the equilibrium there with its quasi-static velocity field (dx/dD times the end speed); the
    kinetic/elastic ratio at the switch is reported. The lead (LEAD_PERIODS) only has to start the
    dynamics before the first crack: on the quasi-static path with its velocity, the rod's slow
    modes are off the dynamic path only by their inertial lag, ~ (v / (omega_1 L))^2 of the shape,
    which rings undamped in bending whatever the lead (a whole period brings it back to its start
    phase); a short lead keeps it near that phase too, so the first crack is that of the full
    period's lead (same joint, D within 2e-5 L, time within the incubation time; the tests).

    The cascade is what breaks within cascade_window [s] (cascade option, default 2 ms) after
    the first crack: the run ends there, waiting at most 1.5 leads and the window for a first
    crack, unless the cascade option duration is beyond the window (the run then lasts 1.5 leads
    and duration, cracks after the window reported as late_fractures)."""

    material: Material
    speed: float
    twist: float = 0.0
    critical_stress: float | None = None
    lambda0: float = REFERENCE_FRAGMENT_LENGTH
    v0: float = REFERENCE_SPEED
    min_fragment_length: float | None = None
    lead_periods: float = LEAD_PERIODS
    n_elements: int | str = "auto"
    criterion: str = "paper"
    fracture_model: str | FractureModel | None = None
    cascade: dict = field(default_factory=dict)

    def run(self) -> CascadeResult:
        """Quasi-static loading to the switch point, then dynamics with moving ends and the cascade."""
        check_plan(self.plan())
        mat = self.material
        speed = require_positive("speed", self.speed, "m/s")
        lead = require_nonnegative("lead_periods", self.lead_periods)
        lam = (float(quench_fragment_length(speed, self.lambda0, self.v0))
               if self.min_fragment_length is None else self.min_fragment_length)
        sigma_c = critical_stress_value(self.critical_stress, mat)
        options = dict(self.cascade)
        res = resolve(mat, lam, self.n_elements, options.pop("dt", None), self.fracture_model)
        disorder, modulus = check_strength_options(options.get("strength_disorder", 0.0),
                                                   options.get("weibull_modulus"))
        strengths = None
        if uniform_strength(disorder, modulus):
            d_fracture, eq_f = fracture_end_distance(mat, sigma_c, self.twist, criterion=self.criterion,
                                                     n_elements=res.n_elements)
        else:  # the switch point from the rod's own strengths: the dynamics start before its first crack
            strengths, d_fracture, eq_f = weakest_link_fracture(
                mat, sigma_c, self.twist, lam, res.n_elements, disorder, modulus, options.get("seed"),
                criterion=self.criterion)
        period = 2.0 * math.pi / mat.bending_mode_frequency(1)
        d_switch = min(d_fracture + speed * lead * period, mat.length * (1.0 - 1e-4))
        eq = equilibrium(mat, d_switch, self.twist, initial=eq_f, criterion=self.criterion)
        eq, shape = imperfect_equilibrium(eq, options.pop("shape_disorder", 0.0), options.get("seed"))
        rod = eq.rod.copy()
        # quasi-static velocity field: the shape's change along the branch times dD/dt = -speed
        dx_dd, dtheta_dd = end_distance_derivative(eq)
        rod.velocities[:] = -speed * dx_dd
        rod.twist_rate[:] = -speed * dtheta_dd
        boundary = (Hinged("start", velocity=(0.5 * speed, 0.0, 0.0), twist_angle=0.0),
                    Hinged("end", velocity=(-0.5 * speed, 0.0, 0.0), twist_angle=self.twist))
        rod.velocities += np.array([0.5 * speed, 0.0, 0.0])  # both ends move, at +-speed / 2
        window = options.get("cascade_window", CASCADE_WINDOW)
        after = options.pop("duration", window)
        options.setdefault("stop_at_window", after <= window)
        result = run_cascade(rod, boundary, sigma_c, lam, criterion=self.criterion,
                             duration=(d_switch - d_fracture) / speed * 1.5 + after, dt=res.dt,
                             fracture_model=self.fracture_model, strengths=strengths, **options)
        first = result.events[0].time if result.events else float("nan")
        return replace(result, settings=replace(
            result.settings, mode="quench", protocol="quench", speed=speed, twist=self.twist,
            end_distance=d_switch - speed * first if result.events else None,
            quasi_static_end_distance=d_fracture, switch_end_distance=d_switch,
            kinetic_to_elastic=float(kinetic_to_bending_ratio(mat, speed, eq.kappa_max)),
            **shape, converged_n_elements=res.auto_n_elements))

    def plan(self) -> RunPlan:
        """What the quench will take (resources.RunPlan), from the settings alone: the dynamics
        from the switch point last at most 1.5 lead times (lead_periods fundamental periods, or
        the time the ends take to close the rod's length) and the cascade window (or the
        cascade's duration beyond it)."""
        mat = self.material
        speed = require_positive("speed", self.speed, "m/s")
        lam = (float(quench_fragment_length(speed, self.lambda0, self.v0))
               if self.min_fragment_length is None else self.min_fragment_length)
        options = self.cascade
        res = resolve(mat, lam, self.n_elements, options.get("dt"), self.fracture_model, warn=False)
        period = 2.0 * math.pi / mat.bending_mode_frequency(1)
        lead = min(require_nonnegative("lead_periods", self.lead_periods) * period, mat.length / speed)
        window = require_positive("cascade_window", options.get("cascade_window", CASCADE_WINDOW), "s")
        duration = 1.5 * lead + require_positive("duration", options.get("duration", window), "s")
        return cascade_plan(mat, res.n_elements + 1, res.dt, duration, options.get("sample_interval", 1e-5),
                            fracture_model(self.fracture_model), lam, options.get("measure_C", True),
                            "the quench", (("lower", "speed"),))


# --- sweeps -------------------------------------------------------------------------------

#: the settings a sweep point may carry, by group, with the kind of each (units.DIMENSIONS or
#: units.PLAIN_KINDS): the material's constants, run_cascade's options, the fracture model's,
#: and the experiment's own
MATERIAL_KINDS = {"length": "length", "radius": "length", "density": "density",
                  "youngs_modulus": "stress", "poisson_ratio": "dimensionless", "twist_damping": "rate",
                  "critical_stress": "stress", "min_fragment_length": "length"}
CASCADE_KINDS = {"duration": "time", "cascade_window": "time", "dt": "time", "strength_disorder": "dimensionless",
                 "weibull_modulus": "dimensionless", "shape_disorder": "length", "freeze_fragments": "bool"}
MODEL_KINDS = {"fracture_model": "str", "crack_speed": "speed", "incubation_time": "time"}
EXPERIMENT_KINDS = {"seed": "int", "n_elements": "elements", "criterion": "str", "twist": "angle",
                    "end_distance": "length", "sigma_c": "stress", "speed": "speed", "lambda0": "length",
                    "v0": "speed", "lead_periods": "dimensionless", "drive": "str", "imperfection": "length"}
POINT_KINDS = {"protocol": "str", "material": "str", **MATERIAL_KINDS, **CASCADE_KINDS, **MODEL_KINDS,
               **EXPERIMENT_KINDS}
MATERIAL_KEYS = tuple(MATERIAL_KINDS)
CASCADE_KEYS = tuple(CASCADE_KINDS)
MODEL_KEYS = tuple(MODEL_KINDS)
QUENCH_KEYS = ("lambda0", "v0", "lead_periods")
IMPACT_KEYS = ("drive", "imperfection")
PROTOCOLS = ("twist", "quench", "impact")
#: the cascade options an impact point gives Impact itself
IMPACT_TIMING = ("seed", "duration", "dt", "cascade_window")


@dataclass(frozen=True)
class PointSpec:
    """A sweep point's settings, parsed and checked: its protocol ('twist': cascade.replay of an
    end_distance or cascade.predict with critical_stress; 'quench': Quench; 'impact': Impact),
    its material and the other keyword arguments."""

    protocol: str
    material: Material
    settings: dict

    def run(self, ladders: LoadingLadders | None = None) -> CascadeResult:
        """The point's experiment (twist protocol: loading steps taken from and kept in ladders)."""
        settings = dict(self.settings)
        if self.protocol == "quench":
            return Quench(self.material, **settings).run()
        options = settings.pop("cascade")
        if self.protocol == "impact":
            from .impact import Impact

            settings.pop("twist")
            timing = {k: options.pop(k) for k in IMPACT_TIMING if k in options}
            return Impact(self.material, **settings, **timing).run(**options)
        end_distance, critical_stress = settings.pop("end_distance"), settings.pop("critical_stress")
        if end_distance is not None:
            return replay(self.material, end_distance, **settings, **options, ladders=ladders)
        return predict(self.material, critical_stress=critical_stress, **settings, **options,
                       ladders=ladders)

    def plan(self) -> RunPlan:
        """What the point's run will take (resources.RunPlan), from its settings alone, as run() runs it."""
        settings = dict(self.settings)
        if self.protocol == "quench":
            return Quench(self.material, **settings).plan()
        options = settings.pop("cascade")
        if self.protocol == "impact":
            from .impact import Impact

            timing = {k: options[k] for k in IMPACT_TIMING if k in options}
            return Impact(self.material, **{k: v for k, v in settings.items() if k != "twist"}, **timing).plan()
        model, lam = settings["fracture_model"], self.material.min_fragment_length
        res = resolve(self.material, lam, settings["n_elements"], options.get("dt"), model, warn=False)
        return options_plan(self.material, res, options, model, lam)


def point_spec(params: dict) -> PointSpec:
    """Flat settings (SI; the keys of POINT_KINDS, labels 'index' and 'sample' ignored) as a
    checked PointSpec, without statics or dynamics (well under a millisecond): ParameterError
    naming the first bad, missing or unknown setting (TypeError or ValueError for a value of the
    wrong type). What only the run can tell (e.g. a rod that buckles away) still fails there."""
    from .fracture import criterion_code
    from .statics import check_twist, check_twist_below_yield

    params = {k: v for k, v in params.items() if k not in ("index", "sample")}
    protocol = params.pop("protocol", "twist")
    if protocol not in PROTOCOLS:
        raise ParameterError(f"protocol must be one of {', '.join(map(repr, PROTOCOLS))}, got {protocol!r}")
    if "critical_stress" in params and "sigma_c" in params:
        raise ParameterError("critical_stress and sigma_c are the same setting (the critical stress); give one")
    own_lam = params.pop("min_fragment_length", None) if protocol in ("quench", "impact") else None
    material = preset(params.pop("material", "spaghetti"), **{k: params.pop(k) for k in MATERIAL_KEYS if k in params})
    cascade = _cascade_options(params)
    model = fracture_model(params.pop("fracture_model", None),
                           **{k: float(params.pop(k)) for k in MODEL_KEYS[1:] if k in params})
    n_elements = parse_elements(params.pop("n_elements", "auto"))
    criterion = params.pop("criterion", "paper")
    criterion_code(criterion)
    twist = check_twist(params.pop("twist", 0.0))
    if protocol == "twist":
        settings, lam, sigma = _twist_settings(params, material)
    elif protocol == "quench":
        settings, lam, sigma = _quench_settings(params, material, own_lam)
    else:
        settings, lam, sigma = _impact_settings(params, material, own_lam, twist, cascade)
    if sigma is not None:
        check_twist_below_yield(material, twist, sigma, criterion)
    if params:
        raise ParameterError(f"unknown settings {sorted(params)}; valid: {', '.join(POINT_KINDS)}")
    spec = PointSpec(protocol, material, {**settings, "twist": twist, "n_elements": n_elements,
                                     "criterion": criterion, "fracture_model": model, "cascade": cascade})
    check_plan(spec.plan())  # what the run would take, before it starts (resources)
    return spec


def _cascade_options(params: dict) -> dict:
    """run_cascade's options among params (CASCADE_KEYS and seed, taken out of params), checked."""
    from .cascade import check_seed

    options = {k: params.pop(k) for k in CASCADE_KEYS if k in params}
    require_positive("duration", options.get("duration", 2e-3), "s")
    require_positive("cascade_window", options.get("cascade_window", CASCADE_WINDOW), "s")
    require_nonnegative("shape_disorder", options.get("shape_disorder", 0.0))
    check_strength_options(options.get("strength_disorder", 0.0), options.get("weibull_modulus"))
    if not isinstance(options.get("freeze_fragments", True), (bool, np.bool_)):
        raise ParameterError(f"freeze_fragments must be true or false, got {options['freeze_fragments']!r}")
    seed = params.pop("seed", None)
    if seed is not None:
        options["seed"] = check_seed(int(seed))
    return options


def _twist_settings(params: dict, material: Material) -> tuple[dict, float, float | None]:
    """(replay's end_distance or predict's critical_stress, lambda [m], sigma_c [Pa] or None) from
    params (taken out of it): replay an end_distance or predict with sigma_c, not both."""
    from .statics import check_end_distance

    end_distance, sigma_c = params.pop("end_distance", None), params.pop("sigma_c", None)
    if end_distance is not None and sigma_c is not None:
        raise ParameterError("give end_distance (replay) or sigma_c (predict), not both")
    if end_distance is not None:
        check_end_distance(end_distance, material.length)
        sigma = material.critical_stress
    else:
        sigma = critical_stress_value(sigma_c, material)
    if material.min_fragment_length is None:
        raise ParameterError("min_fragment_length must be given (>= 0 m): the material has none")
    return ({"end_distance": end_distance, "critical_stress": sigma_c},
            _breakable(material.min_fragment_length, material), sigma)


def _breakable(lam: float, material: Material) -> float:
    """lam [m], or ParameterError beyond L / 2, where no joint leaves two pieces of at least lam (the
    cascade's fracture_candidates) and the rod cannot break."""
    if lam > material.length / 2:
        raise ParameterError(f"min_fragment_length must be at most L / 2 = {material.length / 2:g} m for the "
                             f"rod to break at all, got {lam:g} m")
    return lam


def _quench_settings(params: dict, material: Material, lam: float | None) -> tuple[dict, float, float]:
    """(Quench's speed, critical_stress, QUENCH_KEYS given and min_fragment_length lam [m] if given,
    lambda [m], sigma_c [Pa]) from params (taken out of it): a speed is required, lambda (lam, else
    lambda(v)) must be at most L / 2, and lam excludes lambda0 and v0 (which only make lambda(v))."""
    from dataclasses import fields

    if params.get("speed") is None:
        raise ParameterError("protocol 'quench' needs a speed (e.g. speed = '3 mm/s' in [grid] or [fixed])")
    speed = require_positive("speed", params.pop("speed"), "m/s")
    given = {k: float(params.pop(k)) for k in QUENCH_KEYS if k in params}
    value = {**{f.name: f.default for f in fields(Quench) if f.name in QUENCH_KEYS}, **given}
    require_nonnegative("lead_periods", value["lead_periods"])
    if lam is not None:
        if {"lambda0", "v0"} & set(given):
            raise ParameterError("give min_fragment_length (a fixed lambda) or lambda0 and v0 (lambda(v)), not both")
        given["min_fragment_length"] = _breakable(require_positive("min_fragment_length", lam, "m"), material)
    else:
        lam = float(quench_fragment_length(speed, value["lambda0"], value["v0"]))
        if lam > material.length / 2:
            raise ParameterError(f"speed {speed:g} m/s gives a minimum fragment length lambda(v) = {lam:g} m, "
                                 f"more than half the rod length (L / 2 = {material.length / 2:g} m), so the rod "
                                 "cannot break: use a higher speed")
    sigma_c = params.pop("sigma_c", None)
    sigma = critical_stress_value(sigma_c, material)
    return {"speed": speed, "critical_stress": sigma_c, **given}, lam, sigma


def _impact_settings(params: dict, material: Material, lam: float | None, twist: float,
                     cascade: dict) -> tuple[dict, float, float]:
    """(Impact's speed, drive, imperfection, critical_stress and lambda, lambda [m], sigma_c [Pa])
    from params (taken out of it): a speed is required; no twist, shape disorder or frozen fragments."""
    from .impact import DEFAULT_IMPERFECTION, DEFAULT_MIN_FRAGMENT_LENGTH, IMPACT_DRIVES, impact_speed

    if params.get("speed") is None:
        raise ParameterError("protocol 'impact' needs a speed (e.g. speed = '30 m/s' in [grid] or [fixed])")
    speed = impact_speed(material, params.pop("speed"))  # Impact's own range of speeds
    drive = params.pop("drive", "struck")
    if drive not in IMPACT_DRIVES:
        raise ParameterError(f"drive must be one of {', '.join(map(repr, IMPACT_DRIVES))}, got {drive!r}")
    if twist != 0.0 or cascade.get("shape_disorder", 0.0) or "freeze_fragments" in cascade:
        raise ParameterError("protocol 'impact' takes no twist, shape_disorder or freeze_fragments")
    imperfection = require_nonnegative("imperfection", params.pop("imperfection", DEFAULT_IMPERFECTION), "m")
    lam = DEFAULT_MIN_FRAGMENT_LENGTH if lam is None else require_positive("min_fragment_length", lam, "m")
    _breakable(lam, material)
    sigma_c = params.pop("sigma_c", None)
    sigma = critical_stress_value(sigma_c, material)
    return ({"speed": speed, "drive": drive, "imperfection": imperfection, "critical_stress": sigma_c,
             "min_fragment_length": lam}, lam, sigma)


#: the loading ladders of the twist points this process ran: a sweep's worker loads many end
#: distances of one twist, and each ladder step is solved once (results do not depend on it)
POINT_LADDERS = LoadingLadders()


def run_point(params: dict) -> dict:
    """One experiment from flat settings (SI, see point_spec): protocol 'twist' (twist,
    end_distance or sigma_c), 'quench' (speed, twist, ...) or 'impact' (speed, drive, ...),
    material preset name plus any of MATERIAL_KEYS, cascade options, seed. Returns flat results
    (JSON-able; an impact's with impact.impact_summary's keys too)."""
    spec = point_spec(params)
    result = spec.run(POINT_LADDERS)
    lengths = result.fragment_lengths
    extra = {}
    if spec.protocol == "impact":
        from .impact import impact_summary

        extra = {k: v for k, v in impact_summary(result).items()
                 if k in ("impact_stress_pa", "buckling_wavelength_m", "measured_buckling_wavelength_m",
                          "mean_fragment_length_m", "median_fragment_length_m")}
    return {**extra, "n_fragments": result.n_fragments,
            "smallest_fragment_m": float(lengths.min()),
            "fragment_lengths_m": [float(x) for x in lengths],
            "kappa_c_per_m": result.kappa_c, "sigma_c_pa": result.sigma_c, "C": result.C,
            "end_distance_m": result.settings.get("end_distance"),
            "min_fragment_length_m": result.min_fragment_length,
            "speed_m_s": result.settings.get("speed"),
            "first_fracture_s": result.events[0].time if result.events else None,
            "last_fracture_s": result.events[-1].time if result.events else None,
            "cascade_window_s": result.settings.get("cascade_window"),
            "late_fractures_s": [e.time for e in result.late_fractures],
            "n_elements": result.settings.get("n_elements"), "dt_s": result.settings.get("dt_s"),
            "edges_per_lambda": result.settings.get("edges_per_lambda"),
            "fracture_model": result.settings.get("fracture_model")}


def validate_point(params: dict) -> None:
    """Check one point's settings as run_point reads them (point_spec), without running it:
    ParameterError naming the first bad or missing setting."""
    try:
        point_spec(params)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"bad setting: {exc}") from None


__all__ = ["Quench", "Release", "ReleaseResult", "run_point", "validate_point",
           "point_spec", "PointSpec", "POINT_KINDS", "PROTOCOLS"]
