"""Stress criteria (paper Eqs. 2-5) and the fracture rule; SI units.

Section 1: effective-stress criteria sigma(kappa, theta') and their inverses, the critical curves
kappa_c(theta'), read from the one table of criteria (model.criteria).
Section 2: the fracture rule (its compiled part, beside the time loop, in solvers.loop_template).
Section 3: the fracture model (how a crack starts and opens).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from ..errors import ParameterError, require_nonnegative, require_positive
from .material import Material
from .criteria import criterion as table_criterion
from .criteria import criterion_code, criterion_name, criterion_names  # noqa: F401 (re-exported)
from ..rods.base import rod_model

# =======================================================================================
# Section 1: stress criteria. The criteria are one table, model.criteria (their equations, the
# paper's printed factors and why they are kept): these are the Python views of it.
# =======================================================================================


class _CriterionCodes(Mapping):
    """Criterion name -> integer code of the compiled dispatch, read from the table as it is now."""

    def __getitem__(self, name: str) -> int:
        if name not in criterion_names():
            raise KeyError(name)
        return criterion_names().index(name)

    def __iter__(self):
        return iter(criterion_names())

    def __len__(self) -> int:
        return len(criterion_names())

    def __repr__(self) -> str:
        return repr(dict(self))


#: Criterion names and the integer codes used by compiled loops (model.criteria's order).
CRITERIA: Mapping[str, int] = _CriterionCodes()


def _stress_array(code: int, kappa: np.ndarray, tw: np.ndarray, E: float, mu: float, r: float,
                  out: np.ndarray) -> None:
    """out[k] = effective stress [Pa] of kappa[k] [1/m], tw[k] [rad/m] (1-D float arrays), compiled
    (the stress dispatch of the default rod model's loop, solvers.loop_template.stress_array)."""
    rod_model().compiled().stress_array(code, kappa, tw, E, mu, r, out)


def stress_by_code(code: int, kappa: float, tw: float, E: float, mu: float, r: float) -> float:
    """Effective stress [Pa] of criterion `code` (see CRITERIA) for curvature kappa [1/m] (its
    magnitude) and twist density tw [rad/m]."""
    if isinstance(code, bool) or not isinstance(code, (int, np.integer)) or not 0 <= code < len(CRITERIA):
        raise ParameterError(f"criterion code must be one of 0-{len(CRITERIA) - 1} ({', '.join(CRITERIA)}), "
                             f"got {code!r}")
    out = np.empty(1)
    _stress_array(int(code), np.array([float(kappa)]), np.array([float(tw)]), float(E), float(mu), float(r), out)
    return float(out[0])


def stress_paper(kappa: float, tw: float, E: float, mu: float, r: float) -> float:
    """Effective stress of paper Eq. 2 [Pa] for curvature kappa [1/m] and twist density tw [rad/m]."""
    return stress_by_code(0, kappa, tw, E, mu, r)


def stress_von_mises(kappa: float, tw: float, E: float, mu: float, r: float) -> float:
    """Cross-section von Mises stress of paper Eq. 4 [Pa] for kappa [1/m] and tw [rad/m]."""
    return stress_by_code(1, kappa, tw, E, mu, r)


def stress_principal(kappa: float, tw: float, E: float, mu: float, r: float) -> float:
    """Maximum principal stress of paper Eq. 5 as printed [Pa] for kappa [1/m] (magnitude used) and tw [rad/m]."""
    return stress_by_code(2, kappa, tw, E, mu, r)


def _moduli(material: Material) -> tuple[float, float, float]:
    """(E [Pa], mu [Pa], r [m]) of a material."""
    return float(material.youngs_modulus), float(material.shear_modulus), float(material.radius)


def stress_profile(curvature: np.ndarray, twist_density: np.ndarray, material: Material,
                   criterion: str = "paper") -> np.ndarray:
    """Effective stress [Pa] for curvature [1/m] and twist density [rad/m] arrays (broadcast shape)."""
    code = criterion_code(criterion)
    E, mu, r = _moduli(material)
    kappa, tw = np.broadcast_arrays(np.asarray(curvature, dtype=float),
                                    np.asarray(twist_density, dtype=float))
    out = np.empty(kappa.shape)
    _stress_array(code, np.ascontiguousarray(kappa).reshape(-1), np.ascontiguousarray(tw).reshape(-1),
                  E, mu, r, out.reshape(-1))
    return out


def critical_stress_value(sigma_c: float | None, material: Material) -> float:
    """sigma_c [Pa], taken from material.critical_stress when None; ParameterError unless > 0."""
    if sigma_c is None:
        if material.critical_stress is None:
            raise ParameterError("sigma_c must be given (> 0 Pa): the material has no critical_stress")
        sigma_c = material.critical_stress
    return require_positive("sigma_c", sigma_c, "Pa")


def yield_twist_density(sigma_c: float | None, material: Material, criterion: str = "paper") -> float:
    """Twist density [rad/m] at which pure torsion reaches sigma_c [Pa] (kappa_c = 0)."""
    entry = table_criterion(criterion)
    sc = critical_stress_value(sigma_c, material)
    _E, mu, r = _moduli(material)
    return entry.yield_factor * sc / (mu * r)


def critical_curvature(sigma_c: float | None, twist_density: float, material: Material,
                       criterion: str = "paper") -> float:
    """Curvature kappa_c [1/m] at which the stress reaches sigma_c [Pa] under uniform twist density [rad/m]
    (Eq. 3; the criterion's inverse, or its stress solved for kappa where it has none)."""
    entry = table_criterion(criterion)
    sc = critical_stress_value(sigma_c, material)
    tw = float(twist_density)
    if not math.isfinite(tw):
        raise ParameterError(f"twist_density must be finite (rad/m), got {tw!r}")
    E, mu, r = _moduli(material)
    tw_yield = yield_twist_density(sc, material, entry.name)
    if abs(tw) > tw_yield * (1.0 + 8.0 * np.finfo(float).eps):  # slack for rounding in sigma_c
        raise ParameterError(f"twist_density must be in [-{tw_yield:g}, {tw_yield:g}] rad/m for sigma_c={sc:g} Pa "
                             f"({entry.name!r} criterion): twist alone exceeds sigma_c, got {tw!r}")
    ratio = min(abs(tw) / tw_yield, 1.0)
    # sigma_c^2 - (twist-only stress)^2 = sigma_c^2 (1 - ratio)(1 + ratio), without cancellation
    rest = sc * sc * (1.0 - ratio) * (1.0 + ratio)
    if entry.kappa_c is not None:
        return entry.kappa_c(rest, sc, E, mu, r)
    return _solved_kappa_c(criterion_code(entry.name), sc, tw, E, mu, r)


def _solved_kappa_c(code: int, sigma_c: float, tw: float, E: float, mu: float, r: float) -> float:
    """kappa_c [1/m] of a criterion without a closed-form inverse: its stress solved for kappa
    (scipy's brentq; the stress grows with kappa)."""
    from scipy.optimize import brentq

    def excess(kappa: float) -> float:
        return stress_by_code(code, kappa, tw, E, mu, r) - sigma_c

    if excess(0.0) >= 0.0:
        return 0.0
    top = sigma_c / (E * r)
    while excess(top) < 0.0:
        top *= 2.0
    return float(brentq(excess, 0.0, top, xtol=1e-15 * top, rtol=4 * np.finfo(float).eps))


# =======================================================================================
# Section 2: fracture rule
# =======================================================================================
#
# A rod breaks at a joint where the effective stress reaches its critical stress; the crack
# disconnects it there within one time step (cascade.py splits the vertex). A fracture is
# admissible only if both pieces it leaves are at least the minimum fragment length lambda
# long; every admissible joint is checked each step, the most overstressed breaks first
# (solvers.loop_template.find_fracture, find_fracture_averaged).

def fracture_candidates(rod, min_length: float, opening=()) -> np.ndarray:
    """Joints where a crack would leave two pieces of at least min_length [m] on a moving piece (M,) bool.

    The rule is in rest arc length: a joint at s is a candidate if s - s_a >= lambda and
    s_b - s >= lambda, where s_a, s_b are the nearest cracks (or rod ends) on either side; joints
    whose cracks are still opening (vertex indices `opening`) count as cracks already.
    """
    s = rod.arc_length
    start, end = rod.piece_bounds()
    joint = np.zeros(rod.n_vertices, dtype=np.bool_)
    joint[1:-1] = rod.link_on[:-1] & rod.link_on[1:]
    reach = min_length * (1.0 - 1e-9)  # a joint exactly lambda away is admissible despite rounding
    ok = joint & ~rod.frozen_vertex & (s - start >= reach) & (end - s >= reach)
    if len(opening):
        piece = rod.piece_of_vertex()
        for v in opening:
            same = piece == piece[v]
            ok &= ~(same & (np.abs(s - s[v]) < reach))
            ok[v] = False
    return ok


# =======================================================================================
# Section 3: how a crack starts and opens (the fracture model)
# =======================================================================================
#
# "paper": a joint breaks in the step its stress reaches sigma_c and is disconnected within that
#   step, as in the paper's simulations. The bending and twisting moments at the crack drop to
#   zero at once. The Euler-Bernoulli bending equation has no short-wave cut-off (group velocity
#   2 k sqrt(EI / rho A)), so this step excites every wavenumber the mesh carries; on a mesh of
#   edge h the fastest of them run at about 2 sqrt(EI / rho A) / h and reach a joint lambda away
#   at t ~ lambda h / (2 sqrt(EI / rho A)), earlier at every refinement. Outcomes are then a
#   property of the mesh (the paper's 50 elements filter these waves without saying so).
#
# "dynamic" (default): the two standard ingredients of dynamic brittle fracture.
#   1. Finite opening time. A crack running at speed v_c crosses the section in
#      tau_o = 2 r / v_c. While it does, the ligament carries a decaying share of the moments
#      the section carried when the crack started, M(t) = M0 (1 + cos(pi t / tau_o)) / 2, and
#      the force; at t = tau_o the section is cut and both new ends are free. Bending waves
#      are then excited only up to k ~ (tau_o sqrt(EI / rho A))^(-1/2), a physical cut-off that
#      a fine enough mesh resolves. v_c defaults to half the Rayleigh speed, typical of the
#      terminal speed of cracks in brittle amorphous solids (Fineberg & Marder, Phys. Rep.
#      313, 1, 1999; Freund, Dynamic Fracture Mechanics, 1990): tau_o = 3.1 us for spaghetti.
#   2. Incubation time. A brittle solid does not break under a stress pulse shorter than its
#      incubation time tau_i however high the peak: the criterion is that the stress averaged
#      over the last tau_i reaches sigma_c (Petrov & Morozov, J. Appl. Mech. 61, 710, 1994;
#      Morozov & Petrov, Dynamics of Fracture, Springer, 2000). Measured tau_i of brittle
#      glassy polymers (PMMA, Homalite-100, whose moduli are close to spaghetti's) are about
#      10 us, the default. Under quasi-static loading the average is the stress itself, so
#      kappa_c and the critical curves (Eqs. 3-5) are unchanged; in the cascade the short
#      dispersive precursor of each release (periods of a few us, wavenumbers beyond the
#      k r / 2 pi < 0.1 where the paper's Kirchhoff model holds) is averaged out, while the
#      curvature overshoot of the similarity solution, which lasts tens of us, is not.
#   The spatial average over the structural size d = 2 K_Ic^2 / (pi sigma_c^2) of the same
#   criterion is left out: it is well below the edge length of the meshes used here.

FRACTURE_MODELS = ("dynamic", "paper")
CRACK_SPEED_FRACTION = 0.5  # default crack speed over the Rayleigh speed
INCUBATION_TIME = 1e-5  # default incubation time [s]


@dataclass(frozen=True)
class FractureModel:
    """How a crack starts and opens: name "dynamic" (stress averaged over incubation_time [s],
    moments released over 2 r / crack_speed [m/s]) or "paper" (instantaneous start and cut).
    None takes the defaults: CRACK_SPEED_FRACTION times the Rayleigh speed and INCUBATION_TIME."""

    name: str = "dynamic"
    crack_speed: float | None = None
    incubation_time: float | None = None

    def __post_init__(self) -> None:
        if self.name not in FRACTURE_MODELS:
            raise ParameterError(f"fracture_model must be one of {list(FRACTURE_MODELS)}, got {self.name!r}")
        if self.name == "paper" and (self.crack_speed is not None or self.incubation_time is not None):
            raise ParameterError("crack_speed and incubation_time (--crack-speed, --incubation-time) apply to "
                                 "fracture_model='dynamic' (--fracture-model dynamic) only; the paper model "
                                 "breaks instantly")
        if self.crack_speed is not None:
            object.__setattr__(self, "crack_speed", require_positive("crack_speed", self.crack_speed, "m/s"))
        if self.incubation_time is not None:
            object.__setattr__(self, "incubation_time",
                               require_nonnegative("incubation_time", self.incubation_time, "s"))

    def speed(self, material: Material) -> float:
        """Crack speed [m/s] (inf for the paper model)."""
        if self.name == "paper":
            return math.inf
        if self.crack_speed is not None:
            return check_crack_speed(self.crack_speed, material)
        return CRACK_SPEED_FRACTION * material.rayleigh_wave_speed

    def opening_time(self, material: Material) -> float:
        """tau_o = 2 r / crack speed [s]: how long a crack takes to cut the section (0 for the paper model)."""
        return 0.0 if self.name == "paper" else 2.0 * material.radius / self.speed(material)

    def averaging_time(self) -> float:
        """tau_i [s]: the stress is averaged over this long before it is compared with sigma_c (0: not)."""
        if self.name == "paper":
            return 0.0
        return INCUBATION_TIME if self.incubation_time is None else self.incubation_time

    def summary(self, material: Material) -> dict:
        """JSON-ready description."""
        return {"fracture_model": self.name,
                "crack_speed_m_s": None if self.name == "paper" else self.speed(material),
                "opening_time_s": self.opening_time(material),
                "incubation_time_s": self.averaging_time()}


def check_crack_speed(speed: float, material: Material) -> float:
    """A crack speed [m/s] in (0, the material's Rayleigh wave speed]: no crack outruns it
    (Freund, Dynamic Fracture Mechanics, 1990); ParameterError naming the range otherwise.
    (How slow it may be depends on the run: resources.check_times.)"""
    from ..solvers.resources import option_label

    top = material.rayleigh_wave_speed
    if not 0.0 < speed <= top:
        raise ParameterError(f"{option_label('crack_speed') or 'crack_speed'} must be in (0, {top:.4g}] m/s "
                             f"(the Rayleigh wave speed of the material: no crack runs faster), got {speed:.4g} m/s")
    return float(speed)


def fracture_model(spec: "str | FractureModel | None" = None, **options) -> FractureModel:
    """A FractureModel from a name, a FractureModel or None (the default "dynamic"); options
    (crack_speed [m/s], incubation_time [s]) override its fields."""
    if isinstance(spec, FractureModel):
        return replace(spec, **{k: v for k, v in options.items() if v is not None}) if options else spec
    if spec is None:
        spec = "dynamic"
    if not isinstance(spec, str):
        raise ParameterError(f"fracture_model must be one of {list(FRACTURE_MODELS)}, got {spec!r}")
    return FractureModel(spec, **options)
