"""The experiments beyond a single twist-then-bend trial (cascade.replay, cascade.predict): the
quench, a frozen dataclass of its settings with a run() method (the sudden release and the axial
impact live in release.py and impact.py); the built-in protocols' classes (TwistProtocol,
QuenchProtocol here, ImpactProtocol and ReleaseProtocol with their experiments), registered in
experiments_registry; and the sweep's unit of work, `run_point`, which turns a flat dict of settings
(protocol 'twist', 'quench', 'impact' or any registered one) into a flat dict of results through one
parser, `point_spec`, and the protocol's own parse, run and summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from ..model.boundary import Hinged
from ..solvers.cascade import CascadeResult, imperfect_equilibrium, predict, replay, run_cascade
from ..solvers.cascade.experiments import weakest_link_fracture
from ..solvers.cascade.run import CASCADE_WINDOW, check_strength_options, uniform_strength
from .registry import (GROUPS, POINT_KINDS, SETTINGS, PointContext, Protocol, Setting, default,
                       protocol_class, protocol_names, register_protocol)
from ..model.fracture import FractureModel, critical_stress_value, fracture_model
from .impact import ImpactProtocol
from ..errors import ParameterError, require_nonnegative, require_positive
from ..model.material import Material, preset
from .release import Release, ReleaseProtocol, ReleaseResult
from ..rods.base import rod_model
from ..rods.der.resolution import parse_elements
from ..solvers.resources import RunPlan, cascade_plan, check_plan, options_plan
from ..solvers.statics import LoadingLadders, end_distance_derivative, equilibrium, fracture_end_distance
from ..model.theory import (REFERENCE_FRAGMENT_LENGTH, REFERENCE_SPEED, kinetic_to_bending_ratio,
                            quench_fragment_length)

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
        res = rod_model(options.get("rod_model")).resolve(mat, lam, self.n_elements, options.pop("dt", None),
                                                          self.fracture_model)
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
        rods = rod_model(options.get("rod_model"))
        rods.require_statics("the quench (its switch to dynamics just before the quasi-static fracture point)")
        res = rods.resolve(mat, lam, self.n_elements, options.get("dt"), self.fracture_model, warn=False)
        period = 2.0 * math.pi / mat.bending_mode_frequency(1)
        lead = min(require_nonnegative("lead_periods", self.lead_periods) * period, mat.length / speed)
        window = require_positive("cascade_window", options.get("cascade_window", CASCADE_WINDOW), "s")
        duration = 1.5 * lead + require_positive("duration", options.get("duration", window), "s")
        return cascade_plan(mat, res.n_elements + 1, res.dt, duration, options.get("sample_interval", 1e-5),
                            fracture_model(self.fracture_model), lam, options.get("measure_C", True),
                            "the quench", (("lower", "speed"),))


# --- sweeps -------------------------------------------------------------------------------

#: the settings a sweep point may carry, by group, with the kind of each (units.DIMENSIONS or
#: units.PLAIN_KINDS), from the settings registry (experiments_registry): the material's constants,
#: run_cascade's options, the fracture model's, and the experiment's (POINT_KINDS: every registered
#: protocol's own settings too, kept up to date as protocols register)
MATERIAL_KINDS = {name: SETTINGS[name].kind for name in GROUPS["material"] if name != "material"}
CASCADE_KINDS = {name: kind for name, kind in POINT_KINDS.items() if name in GROUPS["cascade"]}
MODEL_KINDS = {name: SETTINGS[name].kind for name in GROUPS["model"]}
MATERIAL_KEYS = tuple(MATERIAL_KINDS)
CASCADE_KEYS = tuple(CASCADE_KINDS)
MODEL_KEYS = tuple(MODEL_KINDS)
#: the quench's own settings besides its speed (QuenchProtocol.settings)
QUENCH_KEYS = ("lambda0", "v0", "lead_periods")
#: the impact's own settings besides its speed, and the cascade options an impact point gives Impact itself
IMPACT_KEYS, IMPACT_TIMING = ("drive", "imperfection"), ImpactProtocol.TIMING


@dataclass(frozen=True)
class PointSpec:
    """A sweep point's settings, parsed and checked: its protocol (a registered protocol's name,
    experiments_registry: 'twist': cascade.replay of an end_distance or cascade.predict with
    critical_stress; 'quench': Quench; 'impact': Impact), its material and the other keyword arguments."""

    protocol: str
    material: Material
    settings: dict

    def run(self, ladders: LoadingLadders | None = None) -> CascadeResult:
        """The point's experiment (twist protocol: loading steps taken from and kept in ladders)."""
        return protocol_class(self.protocol).run(self, ladders)

    def plan(self) -> RunPlan:
        """What the point's run will take (resources.RunPlan), from its settings alone, as run() runs it."""
        return protocol_class(self.protocol).plan(self)


def point_spec(params: dict) -> PointSpec:
    """Flat settings (SI; the keys of POINT_KINDS, labels 'index' and 'sample' ignored) as a
    checked PointSpec, without statics or dynamics (well under a millisecond): ParameterError
    naming the first bad, missing or unknown setting (TypeError or ValueError for a value of the
    wrong type). The protocol (default 'twist') is looked up in the registry and parses its own
    settings (Protocol.parse). What only the run can tell (e.g. a rod that buckles away) still fails there."""
    from ..model.fracture import criterion_code
    from ..solvers.statics import check_twist, check_twist_below_yield

    params = {k: v for k, v in params.items() if k not in ("index", "sample")}
    protocol = protocol_class(params.pop("protocol", "twist"))
    if "critical_stress" in params and "sigma_c" in params:
        raise ParameterError("critical_stress and sigma_c are the same setting (the critical stress); give one")
    own_lam = params.pop("min_fragment_length", None) if protocol.own_min_fragment_length else None
    material = preset(params.pop("material", default("material")),
                      **{k: params.pop(k) for k in MATERIAL_KEYS if k in params})
    cascade = _cascade_options(params)
    model = fracture_model(params.pop("fracture_model", None),
                           **{k: float(params.pop(k)) for k in MODEL_KEYS[1:] if k in params})
    n_elements = parse_elements(params.pop("n_elements", default("n_elements")))
    criterion = params.pop("criterion", default("criterion"))
    criterion_code(criterion)
    twist = check_twist(params.pop("twist", default("twist")))
    settings, _, sigma = protocol.parse(params, PointContext(material, twist, cascade, own_lam))
    if sigma is not None:
        check_twist_below_yield(material, twist, sigma, criterion)
    if params:
        raise ParameterError(f"unknown settings {sorted(params)}; valid: {', '.join(POINT_KINDS)}")
    spec = PointSpec(protocol.name, material, {**settings, "twist": twist, "n_elements": n_elements,
                                              "criterion": criterion, "fracture_model": model, "cascade": cascade})
    check_plan(spec.plan())  # what the run would take, before it starts (resources)
    return spec


def _cascade_options(params: dict) -> dict:
    """run_cascade's options among params (CASCADE_KEYS and seed, taken out of params), checked."""
    from ..rods.base import check_rod_model
    from ..solvers.cascade import check_seed

    options = {k: params.pop(k) for k in CASCADE_KEYS if k in params}
    require_positive("duration", options.get("duration", default("duration")), "s")
    require_positive("cascade_window", options.get("cascade_window", default("cascade_window")), "s")
    require_nonnegative("shape_disorder", options.get("shape_disorder", default("shape_disorder")))
    check_strength_options(options.get("strength_disorder", default("strength_disorder")),
                           options.get("weibull_modulus"))
    if "rod_model" in options:
        check_rod_model(options["rod_model"])
    if not isinstance(options.get("freeze_fragments", True), (bool, np.bool_)):
        raise ParameterError(f"freeze_fragments must be true or false, got {options['freeze_fragments']!r}")
    seed = params.pop("seed", None)
    if seed is not None:
        options["seed"] = check_seed(int(seed))
    return options


def breakable(lam: float, material: Material) -> float:
    """lam [m], or ParameterError beyond L / 2, where no joint leaves two pieces of at least lam (the
    cascade's fracture_candidates) and the rod cannot break."""
    if lam > material.length / 2:
        raise ParameterError(f"min_fragment_length must be at most L / 2 = {material.length / 2:g} m for the "
                             f"rod to break at all, got {lam:g} m")
    return lam


def cascade_point_summary(result: CascadeResult) -> dict:
    """The flat results of a cascade (run_point's, JSON-able): fragments, the fracture's stress and
    curvature, the end distance and speed, crack times, the resolution and fracture model."""
    lengths = result.fragment_lengths
    return {"n_fragments": result.n_fragments,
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
            "fracture_model": result.settings.get("fracture_model"),
            "rod_model": result.settings.get("rod_model")}


class TwistProtocol(Protocol):
    """The paper's protocol: twist by Tw, bend until the first fracture (cascade.replay of a measured
    end_distance, or cascade.predict with sigma_c, default the material's critical stress), then the
    cascade. lambda is the material's min_fragment_length."""

    name = "twist"
    #: its own setting, declared with the generic ones (the commands read it at start-up)
    settings: ClassVar[dict[str, Setting]] = {"end_distance": SETTINGS["end_distance"]}

    @classmethod
    def parse(cls, params: dict, context: PointContext) -> tuple[dict, float, float | None]:
        """(replay's end_distance or predict's critical_stress, lambda [m], sigma_c [Pa] or None) from
        params (taken out of it): replay an end_distance or predict with sigma_c, not both."""
        from ..solvers.statics import check_end_distance

        material = context.material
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
                breakable(material.min_fragment_length, material), sigma)

    @classmethod
    def run(cls, spec: PointSpec, ladders: LoadingLadders | None = None) -> CascadeResult:
        """cascade.replay of the end distance, else cascade.predict (loading steps kept in ladders)."""
        settings = dict(spec.settings)
        options = settings.pop("cascade")
        end_distance, critical_stress = settings.pop("end_distance"), settings.pop("critical_stress")
        if end_distance is not None:
            return replay(spec.material, end_distance, **settings, **options, ladders=ladders)
        return predict(spec.material, critical_stress=critical_stress, **settings, **options, ladders=ladders)

    @classmethod
    def plan(cls, spec: PointSpec) -> RunPlan:
        """The cascade's plan at the point's resolution (resources.options_plan)."""
        settings, options = spec.settings, spec.settings["cascade"]
        model, lam = settings["fracture_model"], spec.material.min_fragment_length
        res = rod_model(options.get("rod_model")).resolve(spec.material, lam, settings["n_elements"],
                                                          options.get("dt"), model, warn=False)
        return options_plan(spec.material, res, options, model, lam)


class QuenchProtocol(Protocol):
    """The quench (Quench): the ends moved together at a speed, lambda = lambda(v) unless the point
    gives min_fragment_length."""

    name = "quench"
    own_min_fragment_length = True
    required = ("speed",)
    settings: ClassVar[dict[str, Setting]] = {
        "speed": Setting("speed", None, "relative speed of the ends, e.g. 3mm/s"),
        "lambda0": Setting("length", Quench.lambda0, "the minimum fragment length lambda(v0) of "
                           "lambda(v) = lambda0 (v / v0)^(-1/4), e.g. 3cm"),
        "v0": Setting("speed", Quench.v0, "the reference speed v0 of lambda(v), e.g. 3mm/s"),
        "lead_periods": Setting("dimensionless", Quench.lead_periods, "the dynamics' lead before the quasi-static "
                                "fracture point, in fundamental bending periods"),
    }

    @classmethod
    def parse(cls, params: dict, context: PointContext) -> tuple[dict, float, float]:
        """(Quench's speed, critical_stress, QUENCH_KEYS given and min_fragment_length if given, lambda
        [m], sigma_c [Pa]) from params (taken out of it): a speed is required, lambda (the point's, else
        lambda(v)) must be at most L / 2, and min_fragment_length excludes lambda0 and v0 (which only
        make lambda(v))."""
        material, lam = context.material, context.min_fragment_length
        if params.get("speed") is None:
            raise ParameterError("protocol 'quench' needs a speed (e.g. speed = '3 mm/s' in [grid] or [fixed])")
        speed = require_positive("speed", params.pop("speed"), "m/s")
        given = {k: float(params.pop(k)) for k in QUENCH_KEYS if k in params}
        value = {**{k: cls.settings[k].default for k in QUENCH_KEYS}, **given}
        require_nonnegative("lead_periods", value["lead_periods"])
        if lam is not None:
            if {"lambda0", "v0"} & set(given):
                raise ParameterError("give min_fragment_length (a fixed lambda) or lambda0 and v0 (lambda(v)), "
                                     "not both")
            given["min_fragment_length"] = breakable(require_positive("min_fragment_length", lam, "m"), material)
        else:
            lam = float(quench_fragment_length(speed, value["lambda0"], value["v0"]))
            if lam > material.length / 2:
                raise ParameterError(f"speed {speed:g} m/s gives a minimum fragment length lambda(v) = {lam:g} m, "
                                     f"more than half the rod length (L / 2 = {material.length / 2:g} m), so the "
                                     "rod cannot break: use a higher speed")
        sigma_c = params.pop("sigma_c", None)
        sigma = critical_stress_value(sigma_c, material)
        return {"speed": speed, "critical_stress": sigma_c, **given}, lam, sigma

    @classmethod
    def run(cls, spec: PointSpec, ladders: LoadingLadders | None = None) -> CascadeResult:
        """Quench.run of the point's settings (ladders unused: the quench loads its own path)."""
        return Quench(spec.material, **spec.settings).run()

    @classmethod
    def plan(cls, spec: PointSpec) -> RunPlan:
        """Quench.plan of the point's settings."""
        return Quench(spec.material, **spec.settings).plan()


#: the built-in protocols, registered in this order (the order their names are listed in messages);
#: the impact's and the release's classes live with their experiments
for _protocol in (TwistProtocol, QuenchProtocol, ImpactProtocol, ReleaseProtocol):
    register_protocol(_protocol)


#: the loading ladders of the twist points this process ran: a sweep's worker loads many end
#: distances of one twist, and each ladder step is solved once (results do not depend on it)
POINT_LADDERS = LoadingLadders()


def run_point(params: dict) -> dict:
    """One experiment from flat settings (SI, see point_spec): protocol 'twist' (twist,
    end_distance or sigma_c), 'quench' (speed, twist, ...), 'impact' (speed, drive, ...) or any
    registered protocol, material preset name plus any of MATERIAL_KEYS, cascade options, seed.
    Returns the protocol's flat results (Protocol.summary, JSON-able; an impact's with
    impact.impact_summary's keys too)."""
    spec = point_spec(params)
    return protocol_class(spec.protocol).summary(spec.run(POINT_LADDERS))


def validate_point(params: dict) -> None:
    """Check one point's settings as run_point reads them (point_spec), without running it:
    ParameterError naming the first bad or missing setting."""
    try:
        point_spec(params)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"bad setting: {exc}") from None


def __getattr__(name: str):
    """PROTOCOLS: the names of the protocols a sweep point may run, as registered now."""
    if name == "PROTOCOLS":
        return protocol_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Quench", "Release", "ReleaseResult", "run_point", "validate_point", "point_spec", "PointSpec",
           "POINT_KINDS", "TwistProtocol", "QuenchProtocol", "register_protocol"]
