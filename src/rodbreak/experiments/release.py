"""The sudden release of a bent rod (Audoly and Neukirch, PRL 95, 095505, 2005): the limit of
adiabatically slow loading followed by a sudden release, which the paper's cascades start from.

A rod held bent (the elastica of the twist protocol at end distance D, or a circular arc of
uniform curvature kappa0 held by clamps) is let go at one point: cut there (default L / 2), or
one end freed. The released curvature runs into the rod as a bending front; for a uniformly
curved rod the curvature follows the similarity solution kappa / kappa0 = f(s / sqrt(c_b t))
(theory.release_curvature_ratio), whose peak 1.428 kappa0 moves as s^2 = 4 pi c_b t. The
overshoot is measured in the window where that solution holds: the peak at least
WINDOW_MIN_EDGES edges from the freed point (resolved by the mesh) and at most
WINDOW_MAX_FRACTION of the free length away (not yet felt by the far end, and for the elastica
where its curvature is still nearly uniform). A second fracture follows where the stress
reaches sigma_c at least lambda from the freed point and the rod ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from ..model.boundary import Clamped
from ..solvers.cascade import release_cut
from ..solvers.cascade.run import CASCADE_WINDOW
from ..solvers.dynamics import DynamicsResult
from .registry import PointContext, Protocol, Setting
from ..model.fracture import criterion_code, fracture_candidates, fracture_model, stress_profile
from ..errors import ParameterError, require_positive
from ..model.material import Material
from ..rods.base import rod_model
from ..solvers.resources import RunPlan, cascade_plan, check_plan
from ..rods.der.rod import Rod
from ..model.theory import RELEASE_PEAK_ETA, RELEASE_PEAK_RATIO, release_curvature_ratio, release_peak_time

#: the similarity window: the curvature peak at least this many edges from the freed point ...
WINDOW_MIN_EDGES = 8
#: ... and at most this fraction of the free length (freed point to the far end of its piece:
#: the release's short, fast waves reach the far end with an amplitude of about sqrt(c_b t) / L
#: and come back reflected; beyond a tenth the peak of a 24 cm arc moves by 2 to 5 %), and no
#: earlier than this many crack opening times (the similarity solution's release is instant)
WINDOW_MAX_FRACTION = 0.15
WINDOW_MIN_OPENINGS = 20
#: the minimum fragment length of a second fracture where the material has none [m]
DEFAULT_MIN_FRAGMENT_LENGTH = 0.03
#: a second fracture needs the stress above sigma_c by this relative margin (not rounding noise
#: of a rod held at sigma_c everywhere, such as an arc)
SECOND_FRACTURE_MARGIN = 1e-9
#: samples over the similarity window by default
WINDOW_SAMPLES = 200
#: the similarity solution is that of a uniformly curved rod: the overshoot is compared with it
#: only where the held curvature over the peak's path (WINDOW_MAX_FRACTION of the free length
#: from the freed point) stays within this fraction of kappa0 (a cut at the elastica's middle:
#: 3 %; its hinged end, which carries no moment: kappa0 ~ 0 and 28 times kappa0)
SIMILARITY_UNIFORMITY = 0.05
#: the fewest elements of a release: a cut needs two edges on each side of its joint
MIN_RELEASE_ELEMENTS = 4
RELEASE_MODES = ("cut", "end")


@dataclass(frozen=True)
class SecondFracture:
    """The first joint where the stress after the release reaches sigma_c: time [s], arc length
    [m], distance from the freed point [m], stress [Pa]."""

    time: float
    position: float
    distance: float
    stress: float

    def as_dict(self) -> dict:
        """JSON-ready fields with units in the names."""
        return {"time_s": self.time, "position_m": self.position, "distance_m": self.distance,
                "stress_pa": self.stress}


@dataclass
class ReleaseResult:
    """A release run: the dynamics after it, the freed point's arc length [m], the curvature
    there just before [1/m] (kappa0), the similarity window [s], and what was measured in it."""

    dynamics: DynamicsResult
    position: float
    initial_curvature: float
    mode: str
    free_length: float
    window: tuple[float, float]
    overshoot: float
    overshoot_time: float
    overshoot_distance: float
    similarity_error: float
    sigma_c: float
    min_fragment_length: float
    second_fracture: SecondFracture | None
    overshoot_note: str | None = None
    sigma_c_note: str | None = None
    cascade_window: float = CASCADE_WINDOW
    late_fractures: list[SecondFracture] = field(default_factory=list)

    def max_curvature_ratio(self, exclusion: float = 0.0, until: float | None = None) -> float:
        """Max curvature at least `exclusion` [m] from the release point and the rod ends, up to
        time `until` [s], over the curvature at the release point before it."""
        s = self.dynamics.final.arc_length
        far = (np.abs(s - self.position) >= exclusion) & (s >= exclusion) & (s <= s[-1] - exclusion)
        times = self.dynamics.times <= (np.inf if until is None else until)
        return float(self.dynamics.curvature[np.ix_(times, far)].max() / self.initial_curvature)

    def similarity_profile(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """(eta (K,), kappa / kappa0 (K,)) at the sample nearest time [s] on the freed point's
        side(s), eta = distance / sqrt(c_b t), for the vertices within half the free length."""
        k = int(np.argmin(np.abs(self.dynamics.times - time)))
        t = float(self.dynamics.times[k])
        distance, near = self.distances()
        eta = distance[near] / math.sqrt(self.dynamics.final.material.bending_constant * t)
        order = np.argsort(eta)
        return eta[order], self.dynamics.curvature[k, near][order] / self.initial_curvature

    def distances(self) -> tuple[np.ndarray, np.ndarray]:
        """Distance of every vertex from the freed point (M,) [m], and the vertices within half
        the free length (M,) bool, where the release is measured."""
        distance = np.abs(self.dynamics.final.arc_length - self.position)
        return distance, distance <= 0.5 * self.free_length

    def summary(self) -> dict:
        """The JSON summary (keys documented in the README)."""
        second = self.second_fracture
        return {"mode": self.mode, "position_m": self.position,
                "initial_curvature_per_m": self.initial_curvature, "free_length_m": self.free_length,
                "window_s": list(self.window), "overshoot": self.overshoot,
                "overshoot_note": self.overshoot_note, "overshoot_theory": RELEASE_PEAK_RATIO,
                "overshoot_time_s": self.overshoot_time,
                "overshoot_distance_m": self.overshoot_distance,
                "similarity_error": self.similarity_error, "sigma_c_pa": self.sigma_c,
                "sigma_c_note": self.sigma_c_note,
                "min_fragment_length_m": self.min_fragment_length,
                "second_fracture": None if second is None else second.as_dict(),
                "cascade_window_s": self.cascade_window,
                "late_fractures": [late.as_dict() for late in self.late_fractures],
                "n_elements": int(self.dynamics.final.n_elements), "dt_s": self.dynamics.dt,
                "rod_model": self.dynamics.final.model.name}

    def __repr__(self) -> str:
        second = ("no second fracture" if self.second_fracture is None else
                  f"second fracture at {self.second_fracture.distance * 100:.2f} cm, "
                  f"{self.second_fracture.time * 1e6:.1f} us")
        return (f"ReleaseResult({self.mode} at s = {self.position * 100:.2f} cm, kappa0 = "
                f"{self.initial_curvature:.4g} 1/m, overshoot {self.overshoot:.4f} (similarity "
                f"{RELEASE_PEAK_RATIO:.4f}), {second}, {self.dynamics.final.n_elements} elements)")


@dataclass(frozen=True)
class Release:
    """A rod bent and suddenly let go (module docstring); where the free length leaves no
    similarity window (the peak would pass WINDOW_MAX_FRACTION of it before WINDOW_MIN_EDGES edges
    or WINDOW_MIN_OPENINGS opening times), the overshoot is NaN (null in JSON). The shape: the
    elastica at end_distance [m] (twist [rad] on its hinged stages), or with curvature [1/m] a
    circular arc held by clamps.
    Released by a cut at `position` [m] (default L / 2; position = L frees the far end instead,
    as mode 'end' does). sigma_c [Pa] (default: the peak stress before the release, the rod
    broke there) and min_fragment_length [m] decide a second fracture, counted where it comes
    within cascade_window [s] of the release (the cascade of every protocol; one after it, where
    the run goes on, is reported as late_fractures); duration [s] (default: the similarity window
    and a quarter more, at least 1 ms, at most the cascade window unless the similarity window
    needs more), dt [s], n_elements and sample_interval [s] (default the window over WINDOW_SAMPLES)."""

    material: Material
    end_distance: float | None = None
    twist: float = 0.0
    position: float | None = None
    duration: float | None = None
    dt: float | None = None
    n_elements: int | str = "auto"
    sample_interval: float | None = None
    curvature: float | None = None
    mode: str = "cut"
    sigma_c: float | None = None
    min_fragment_length: float | None = None
    criterion: str = "paper"
    fracture_model: str = "dynamic"
    cascade_window: float = CASCADE_WINDOW
    rod_model: str = "kirchhoff"

    def run(self) -> ReleaseResult:
        """The held shape, the release, the dynamics and the measurements; n_elements "auto" and
        dt None take the cascade's converged resolution for lambda."""
        mat, length = self.material, self.material.length
        if self.mode not in RELEASE_MODES:
            raise ParameterError(f"mode must be one of {', '.join(map(repr, RELEASE_MODES))}, got {self.mode!r}")
        if (self.end_distance is None) == (self.curvature is None):
            raise ParameterError("give exactly one of end_distance [m] (the elastica) or curvature [1/m] (an arc)")
        criterion_code(self.criterion)
        model = fracture_model(self.fracture_model)
        lam = self._min_fragment_length()
        rods = rod_model(self.rod_model)
        res = rods.resolve(mat, lam, self.n_elements, self.dt, model, warn=False)
        if res.n_elements < MIN_RELEASE_ELEMENTS:
            raise ParameterError(f"n_elements must be at least {MIN_RELEASE_ELEMENTS} for a release (two "
                                 f"edges on each side of the cut), got {res.n_elements}")
        position = length / 2 if self.position is None else float(self.position)
        if not 0.0 < position <= length:
            raise ParameterError(f"position must be in (0, L = {length:g} m], got {position!r}")
        mode = "end" if self.mode == "end" or position >= length * (1 - 1e-12) else "cut"
        if self.sigma_c is not None:
            require_positive("sigma_c", self.sigma_c, "Pa")
        check_plan(self.plan())
        rod, held, held_stress = self._held_shape(res.n_elements)
        rod = rods.adopt(rod, held)  # the held shape in the rod model the release runs in
        peak_stress = float(np.max(held_stress))
        before = rod.curvature()
        s = rod.arc_length
        if mode == "end":
            vertex = rod.n_links - 1          # the joint next to the far end's edge
        else:
            vertex = int(np.clip(np.argmin(np.abs(s - position)), 2, rod.n_links - 2))
        position = float(s[vertex])
        free_length = position if mode == "end" else min(position, length - position)
        window, duration, interval = self._timing(rod.n_elements, free_length, model)
        every = max(1, int(round(interval / res.dt)))
        history, final = release_cut(rod, held, vertex, duration, res.dt, every, model.opening_time(mat))
        dynamics = DynamicsResult(**vars(history), final=final, dt=res.dt,
                                  n_steps=int(round(duration / res.dt)))
        window = (window[0], min(window[1], float(dynamics.times[-1])))
        sigma_c = peak_stress if self.sigma_c is None else float(self.sigma_c)
        result = ReleaseResult(dynamics, position, float(before[vertex]), mode, free_length, window,
                               math.nan, math.nan, math.nan, math.nan, sigma_c, lam, None,
                               similarity_note(before, s, vertex, WINDOW_MAX_FRACTION * free_length),
                               None if self.sigma_c is not None else held_peak_note(held_stress, s, vertex),
                               self.cascade_window)
        _measure(result, self.criterion)
        return result

    def _timing(self, n_elements: int, free_length: float, model) -> tuple[tuple[float, float], float, float]:
        """(the similarity window [s], duration [s], sample interval [s]) of a release of free_length [m]
        on n_elements under the fracture model (defaults: see the class)."""
        mat, length = self.material, self.material.length
        window = (max(float(release_peak_time(mat, WINDOW_MIN_EDGES * length / n_elements)),
                      WINDOW_MIN_OPENINGS * model.opening_time(mat)),
                  float(release_peak_time(mat, WINDOW_MAX_FRACTION * free_length)))
        cascade_window = require_positive("cascade_window", self.cascade_window, "s")
        duration = (max(min(1e-3, cascade_window), 1.25 * window[1]) if self.duration is None
                    else require_positive("duration", self.duration, "s"))
        interval = (window[1] / WINDOW_SAMPLES if self.sample_interval is None
                    else require_positive("sample_interval", self.sample_interval, "s"))
        return window, duration, interval

    def plan(self) -> RunPlan:
        """What the release will take (resources.RunPlan: its history, no incubation window, no
        companion run), from the settings alone: the freed joint as on a uniform mesh."""
        mat, length = self.material, self.material.length
        model = fracture_model(self.fracture_model)
        res = rod_model(self.rod_model).resolve(mat, self._min_fragment_length(), self.n_elements, self.dt, model,
                                                warn=False)
        n, edge = res.n_elements, length / res.n_elements
        position = length / 2 if self.position is None else float(self.position)
        if self.mode == "end" or position >= length * (1 - 1e-12):
            free_length = (n - 1) * edge
        else:
            cut = min(max(round(position / edge), 2), n - 2) * edge
            free_length = min(cut, length - cut)
        _, duration, interval = self._timing(n, free_length, model)
        plan = cascade_plan(mat, n + 1, res.dt, duration, interval, model, 0.0, False, "the release")
        return replace(plan, n_cracks=1, stress_history=False, window_slots=1, incubation_time=0.0)

    def _min_fragment_length(self) -> float:
        """lambda [m]: given, the material's, or DEFAULT_MIN_FRAGMENT_LENGTH."""
        if self.min_fragment_length is not None:
            return require_positive("min_fragment_length", self.min_fragment_length, "m")
        if self.material.min_fragment_length is not None:
            return self.material.min_fragment_length
        return DEFAULT_MIN_FRAGMENT_LENGTH

    def _held_shape(self, n_elements: int) -> tuple[Rod, tuple, np.ndarray]:
        """(rod, its holding boundary conditions, the stress at its vertices (M,) [Pa]) before the release."""
        from ..solvers.dynamics import twist_density

        if self.curvature is not None:
            rod = arc(self.material, require_positive("curvature", self.curvature, "1/m"), n_elements)
            held = (Clamped("start"), Clamped("end"))
        else:
            from ..solvers.statics import loaded_equilibrium

            eq = loaded_equilibrium(self.material, self.end_distance, self.twist, n_elements=n_elements)
            rod, held = eq.rod, eq.boundary
        return rod, held, stress_profile(rod.curvature(), twist_density(rod, held), self.material, self.criterion)


class ReleaseProtocol(Protocol):
    """The sudden release as a registered protocol (Release): the elastica at end_distance (twisted by
    twist) or an arc of curvature, cut at position (or its end freed, mode 'end'); sigma_c and
    min_fragment_length decide a second fracture. Not a sweep point's protocol (sweepable False): its
    results are a ReleaseResult's summary, not a cascade's."""

    name = "release"
    own_min_fragment_length = True
    sweepable = False
    settings: ClassVar[dict[str, Setting]] = {
        "curvature": Setting("curvature", None, "release a circular arc of this uniform curvature kappa0, held "
                             "by clamps, e.g. '10 1/m'", "none: the elastica of --end-distance"),
        "position": Setting("length", None, "arc length of the cut (--mode cut), e.g. 12cm", "L / 2"),
        "mode": Setting("str", Release.mode, "cut: a crack at --position; end: the far end let go (the joint next to "
                        "its holder cut)", metavar="MODE"),
    }

    @classmethod
    def parse(cls, params: dict, context: PointContext) -> tuple[dict, float, None]:
        """(Release's keyword settings, lambda [m], None: the release checks its own stress) from params
        (taken out of it) and the cascade options it takes (duration, dt, cascade_window)."""
        settings = {k: params.pop(k) for k in ("end_distance", "curvature", "position", "mode", "sigma_c")
                    if k in params}
        settings.update({k: context.cascade[k] for k in ("duration", "dt", "cascade_window", "rod_model")
                         if k in context.cascade})
        release = Release(context.material, min_fragment_length=context.min_fragment_length, **settings)
        return {**settings, "min_fragment_length": context.min_fragment_length}, release._min_fragment_length(), None

    @staticmethod
    def _release(spec) -> Release:
        """The point's Release."""
        return Release(spec.material, **{k: v for k, v in spec.settings.items() if k != "cascade"})

    @classmethod
    def run(cls, spec, ladders=None) -> ReleaseResult:
        """Release.run of the point (ladders unused)."""
        return cls._release(spec).run()

    @classmethod
    def plan(cls, spec) -> RunPlan:
        """Release.plan of the point."""
        return cls._release(spec).plan()

    @classmethod
    def summary(cls, result: ReleaseResult) -> dict:
        """The release's JSON summary (ReleaseResult.summary)."""
        return result.summary()

    @classmethod
    def figure(cls, result: ReleaseResult):
        """The release's figure (plots.release.plot_release)."""
        from ..output.plots.release import plot_release

        return plot_release(result)


def arc(material: Material, curvature: float, n_elements: int) -> Rod:
    """A circular arc of uniform curvature [1/m] in the x-y plane, symmetric about x = chord / 2, at rest."""
    s = (np.arange(n_elements) + 0.5) * material.length / n_elements
    return Rod.from_tangent_angles(material, curvature * (s - 0.5 * material.length))


def held_curvature_spread(curvature: np.ndarray, arc_length: np.ndarray, vertex: int, reach: float) -> float:
    """Largest |kappa - kappa0| / kappa0 of the held curvature (M,) [1/m] at the joints (not the
    rod's two end vertices) within reach [m] of the freed vertex (kappa0 its curvature; inf where it is 0)."""
    kappa = np.abs(np.asarray(curvature, dtype=float))
    kappa0 = float(kappa[vertex])
    near = np.abs(arc_length - arc_length[vertex]) <= reach
    near[[0, -1]] = False
    spread = float(np.max(np.abs(kappa[near] - kappa0), initial=0.0))
    return spread / kappa0 if kappa0 > 0.0 else math.inf


def similarity_note(curvature: np.ndarray, arc_length: np.ndarray, vertex: int, reach: float) -> str | None:
    """Why the similarity solution does not describe this release (the held curvature (M,) [1/m]
    not uniform within reach [m] of the freed vertex: SIMILARITY_UNIFORMITY), or None where it does."""
    spread = held_curvature_spread(curvature, arc_length, vertex, reach)
    if spread <= SIMILARITY_UNIFORMITY:
        return None
    kappa0 = abs(float(curvature[vertex]))
    why = ("; the freed point carries almost no bending moment (a hinged end), so the release launches no "
           "front of kappa0" if spread > 1.0 else "")
    return (f"no similarity comparison: the similarity solution is that of a uniformly curved rod, but the "
            f"held curvature within {reach * 100:.3g} cm of the freed point differs from its value there "
            f"(kappa0 = {kappa0:.3g} 1/m) by up to {100 * spread:.3g} % (at most "
            f"{100 * SIMILARITY_UNIFORMITY:g} %){why}")


def held_peak_note(stress: np.ndarray, arc_length: np.ndarray, vertex: int) -> str | None:
    """Why a second fracture under the default sigma_c (the held peak stress, of stress (M,) [Pa])
    says little where the rod is not freed at its peak (below it by more than SIMILARITY_UNIFORMITY
    at the freed vertex): the rod is held at its strength elsewhere, so any rise there breaks it. None otherwise."""
    peak = int(np.argmax(stress))
    if stress[vertex] >= (1.0 - SIMILARITY_UNIFORMITY) * stress[peak]:
        return None
    return (f"sigma_c defaults to the held peak stress {stress[peak] / 1e6:.4g} MPa, reached at s = "
            f"{arc_length[peak] * 100:.3g} cm, not at the freed point ({stress[vertex] / 1e6:.3g} MPa there): the "
            "rod is held at its strength there and breaks at any rise of its stress; give the strength of a "
            "rod that held (--critical-stress)")


def _no_window_note(result: ReleaseResult) -> str:
    """Why a release has no similarity window: its bounds [s] the wrong way round."""
    return (f"no similarity window: the curvature peak passes {WINDOW_MAX_FRACTION:g} of the free length "
            f"at {result.window[1] * 1e6:.3g} us, before {WINDOW_MIN_EDGES} edges from the freed point and "
            f"{WINDOW_MIN_OPENINGS} crack opening times ({result.window[0] * 1e6:.3g} us): a longer free "
            "length (--mode end), a finer mesh or --fracture-model paper")


def _measure(result: ReleaseResult, criterion: str) -> None:
    """Fill in the overshoot, its time and place, the similarity error and the second fracture,
    the overshoot only where the similarity solution applies (overshoot_note: why not)."""
    dyn = result.dynamics
    mat = dyn.final.material
    distance, near = result.distances()
    in_window = (dyn.times >= result.window[0]) & (dyn.times <= result.window[1])
    if result.overshoot_note is None and not np.any(in_window):
        result.overshoot_note = _no_window_note(result)
    if result.overshoot_note is None:
        ratio = dyn.curvature[np.ix_(in_window, near)] / result.initial_curvature
        k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        result.overshoot = float(ratio[k, j])
        result.overshoot_time = float(dyn.times[in_window][k])
        result.overshoot_distance = float(distance[near][j])
        t = float(dyn.times[in_window][-1])
        eta = distance[near] / math.sqrt(mat.bending_constant * t)
        inside = eta <= 2.0 * RELEASE_PEAK_ETA   # the front and the peak, where the wave has arrived
        result.similarity_error = float(np.max(np.abs(
            dyn.curvature[np.flatnonzero(in_window)[-1], near][inside] / result.initial_curvature
            - release_curvature_ratio(eta[inside]))))
    second = _second_fracture(result, criterion)
    if second is not None and second.time > result.cascade_window * (1.0 + 1e-12):
        result.late_fractures = [second]   # after the cascade window: not the cascade's
        second = None
    result.second_fracture = second


def _second_fracture(result: ReleaseResult, criterion: str) -> SecondFracture | None:
    """The first sample and joint where the stress reaches sigma_c at least lambda from the freed
    point and the rod ends (fracture.fracture_candidates), or None; the release at t = 0 is the
    first crack."""
    dyn, lam = result.dynamics, result.min_fragment_length
    rod = dyn.final
    ok = fracture_candidates(rod, lam) & (np.abs(rod.arc_length - result.position) >= lam)
    if not np.any(ok):
        return None
    stress = stress_profile(dyn.curvature[:, ok], dyn.twist_density[:, ok], rod.material, criterion)
    over = np.flatnonzero(np.any(stress >= result.sigma_c * (1.0 + SECOND_FRACTURE_MARGIN), axis=1))
    if over.size == 0:
        return None
    k = int(over[0])
    j = int(np.argmax(stress[k]))
    s = float(rod.arc_length[ok][j])
    return SecondFracture(float(dyn.times[k]), s, abs(s - result.position), float(stress[k, j]))


__all__ = ["Release", "ReleaseResult", "SecondFracture", "arc", "RELEASE_MODES",
           "WINDOW_MIN_EDGES", "WINDOW_MAX_FRACTION"]
