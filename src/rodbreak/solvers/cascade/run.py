"""The cascade itself: the compiled loop called stretch by stretch, a crack started, opened and
cut, loose pieces frozen, the histories of the stretches merged in the final vertex layout, and
C from a companion run."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ...rods.der import kernels
from ...model import theory
from ...model.boundary import Assembled, assemble
from ..dynamics import check_time_step, impose_boundary_velocities
from ...model.fracture import FractureModel, criterion_code, criterion_name, fracture_candidates, stress_profile
from ...model.fracture import fracture_model as make_fracture_model
from ..history import History, concatenate
from ...errors import ParameterError, require_nonnegative, require_positive
from ..resources import CASCADE_WINDOW, COMPANION_HISTORY_BYTES, RunPlan, cascade_plan, check_plan, companion_every
from ...rods.base import RodModel
from ...rods.base import rod_model as rod_model_of
from ...rods.der.rod import Rod
from ..driver import Driver, chunk_steps, sample_steps
from ...model.strength import check_modulus, check_strength_disorder, joint_segment_lengths, weibull_strengths

from .result import CascadeResult, CascadeSettings, FractureEvent


#: memory the companion run behind C may use for its history [bytes]
C_HISTORY_BYTES = COMPANION_HISTORY_BYTES

#: a joint on the point of fracture at t = 0 gets a strength this fraction below its stress, so
#: that rounding in the compiled loop's stress cannot keep it from breaking in the first step
BREAK_MARGIN = 1e-12


@dataclass
class _Segment:
    """History of the run between two fractures, in that stretch's vertex layout (it had seen
    the first n_inserts vertex insertions)."""

    history: History
    n_inserts: int


def _strengths(rod: Rod, sigma_c: float, disorder: float, weibull_modulus: float | None,
               rng: np.random.Generator) -> np.ndarray:
    """Critical stress at each vertex (M,) [Pa]: strength_profile, or with weibull_modulus
    Weibull strengths of the joints' Voronoi cells whose weakest has scale sigma_c (the rod's
    length the reference)."""
    if weibull_modulus is None:
        return strength_profile(rod.n_vertices, sigma_c, disorder, rng)
    cells = joint_segment_lengths(rod.rest_lengths, rod.link_on)
    return weibull_strengths(cells, sigma_c, weibull_modulus, float(cells.sum()), rng)


def strength_profile(n_vertices: int, sigma_c: float, disorder: float,
                     rng: np.random.Generator) -> np.ndarray:
    """Critical stress at each vertex (M,) [Pa]: sigma_c (1 + disorder xi), xi standard normal, floored at sigma_c / 10."""
    if disorder == 0.0:
        return np.full(n_vertices, sigma_c)
    return sigma_c * np.maximum(1.0 + disorder * rng.standard_normal(n_vertices), 0.1)


def check_strength_options(strength_disorder: float, weibull_modulus: float | None) -> tuple[float, float | None]:
    """(strength_disorder, weibull_modulus) checked: a relative spread in [0, 0.3], or a Weibull modulus, not both."""
    strength_disorder = check_strength_disorder(strength_disorder)
    if weibull_modulus is not None:
        weibull_modulus = check_modulus(weibull_modulus)
        if strength_disorder > 0.0:
            raise ParameterError("give strength_disorder or weibull_modulus, not both")
    return strength_disorder, weibull_modulus


def uniform_strength(strength_disorder: float = 0.0, weibull_modulus: float | None = None) -> bool:
    """Whether every joint has the strength sigma_c (no strength disorder, no Weibull strengths)."""
    return not strength_disorder and weibull_modulus is None


def joint_strengths(rod: Rod, sigma_c: float, strength_disorder: float = 0.0,
                    weibull_modulus: float | None = None, seed: int | None = None) -> np.ndarray:
    """Critical stress at each vertex of the rod's mesh (M,) [Pa] at the scale sigma_c [Pa], drawn
    as run_cascade draws them for this seed (the same stream: a run is reproducible by its seed)."""
    strength_disorder, weibull_modulus = check_strength_options(strength_disorder, weibull_modulus)
    sigma_c = require_positive("sigma_c", sigma_c, "Pa")
    return _strengths(rod, sigma_c, strength_disorder, weibull_modulus, np.random.default_rng(check_seed(seed)))


def joint_stresses(rod: Rod, boundary, material, criterion: str) -> np.ndarray:
    """Effective stress at every vertex of a rod as it is (M,) [Pa]."""
    from ..dynamics import twist_density

    return stress_profile(rod.curvature(), twist_density(rod, boundary), material, criterion)


def joint_energy(rod: Rod, vertex: int) -> float:
    """Elastic energy stored at one joint [J] (the rod model's joint_energy)."""
    return rod.model.joint_energy(rod, vertex)


def _freeze_loose_pieces(rod: Rod, bc: Assembled) -> float:
    """Freeze every moving piece held by no boundary condition; returns the kinetic energy removed [J]."""
    held_vertices = set(bc.con_vertex.tolist()) | set(bc.stage_link.tolist()) | set(
        (bc.stage_link + 1).tolist())
    removed = 0.0
    mass, inertia = rod.vertex_mass, rod.link_inertia
    for first, last in rod.pieces():
        if rod.frozen_vertex[first] or any(v in held_vertices for v in range(first, last + 1)):
            continue
        vs, ls = slice(first, last + 1), slice(first, last)
        removed += 0.5 * float(np.sum(mass[vs] * np.sum(rod.velocities[vs] ** 2, axis=1)))
        removed += 0.5 * float(np.sum(inertia[ls] * rod.twist_rate[ls] ** 2))
        rod.velocities[vs] = 0.0
        rod.twist_rate[ls] = 0.0
        rod.frozen_vertex[vs] = True
        rod.frozen_link[ls] = True
    return removed


def _final_index_maps(inserts: list[int], n_final: int, n_seen: int) -> tuple[np.ndarray, np.ndarray]:
    """For a stretch that had seen the first n_seen vertex insertions: index of each final vertex
    (M,) and final link (M-1,) in that stretch's layout (-1 for a crack not there yet)."""
    vertex = np.arange(n_final)
    link = np.arange(n_final - 1)
    for p in reversed(inserts[n_seen:]):  # p = new vertex index; the crack is link p - 1
        vertex = np.where(vertex >= p, vertex - 1, vertex)
        link = np.where(link == p - 1, -1, np.where(link > p - 1, link - 1, link))
    return vertex, link


def _in_final_layout(seg: _Segment, inserts: list[int], n_final: int) -> History:
    """A stretch's history with its vertices and links mapped to the final layout."""
    vmap, lmap = _final_index_maps(inserts, n_final, seg.n_inserts)
    h = seg.history
    twist = h.twist[:, np.maximum(lmap, 0)]
    twist[:, lmap < 0] = np.nan
    return History(h.times, h.positions[:, vmap], twist, h.curvature[:, vmap],
                   h.twist_density[:, vmap], h.energies)


def _merge(segments: list[_Segment], inserts: list[int], n_final: int) -> History:
    """Concatenate the stretches' histories in the final vertex layout."""
    return concatenate([_in_final_layout(seg, inserts, n_final) for seg in segments])


#: why a cascade ended: every joint left is inadmissible (no piece holds two of at least lambda
#: either side of it: nothing can break any more, exactly), the run's duration, the cascade window
STOP_NO_JOINT = "no admissible joint"
STOP_REASONS = (STOP_NO_JOINT, "duration", "cascade window")


def _assemble_at(state: Rod, boundary, time: float) -> Assembled:
    """Boundary arrays for the rod as it is now, stage angles advanced to time [s]."""
    bc = assemble(state, boundary)
    bc.stage_angle += bc.stage_rate * time
    return bc


@dataclass
class _Opening:
    """A crack running through the section at joint `vertex` since step `start_step`, through at
    `end_step`; moments = the compiled loop's coh_real row, state its coh_state row; `event` is
    the index of its FractureEvent."""

    vertex: int
    start_step: int
    end_step: int
    moments: np.ndarray
    state: np.ndarray
    event: int


def _start_opening(state: Rod, vertex: int, step: int, dt: float, opening_time: float,
                   event: int) -> _Opening:
    """A crack starting at a joint: the model's crack-start moments and energies, from step on."""
    moments = state.model.crack_start(state, vertex)
    moments[kernels.COH_START] = step * dt
    n_open = max(1, int(np.ceil(opening_time / dt - 1e-9)))
    q0 = moments[kernels.COH_EB0] + moments[kernels.COH_ET0]
    return _Opening(vertex, step, step + n_open, moments, np.array([0.0, q0, 1.0]), event)


class _CascadeRun:
    """The state of one cascade between calls of the compiled loop: the rod, its boundary arrays,
    strengths, cracks that are opening, and the history so far."""

    def __init__(self, state: Rod, boundary, strength: np.ndarray, lam: float, code: int,
                 dt: float, sample_every: int, opening_time: float, freeze_fragments: bool,
                 incubation_time: float = 0.0, initial_stress: np.ndarray | None = None,
                 progress: Callable[[float, float], None] | None = None):
        self.state, self.boundary, self.strength = state, boundary, strength
        self.progress = progress  # progress(time, duration) [s] after each call of the compiled loop
        self.lam, self.code, self.dt, self.sample_every = lam, code, dt, sample_every
        self.opening_time, self.freeze_fragments = opening_time, freeze_fragments
        self.bc = _assemble_at(state, boundary, 0.0)
        # stress history of the incubation-time criterion: before t = 0 the rod was at rest in
        # the loaded state, so every slot starts at the initial stress
        n_avg = max(1, int(round(incubation_time / dt)))
        start = np.zeros(state.n_vertices) if initial_stress is None else initial_stress
        self.ring = np.repeat(start[:, None], n_avg, axis=1)
        self.ring_sum = self.ring.sum(axis=1)
        self.ring_info = np.array([0, -1], dtype=np.int64)
        self.energy = np.zeros(kernels.N_ENERGY)
        self.segments: list[_Segment] = []
        self.events: list[FractureEvent] = []
        self.inserts: list[int] = []
        self.openings: list[_Opening] = []
        self.frozen_kinetic = 0.0
        self.kappa_c = float("nan")
        self.after_first = None
        self.step = 0
        self.first_step: int | None = None  # the step of the first crack
        self.window_steps: int | None = None  # stop this many steps after the first crack (None: go on)
        self.skip_entry = False
        self.full_history = True   # False: curvature only (the companion run behind C)
        self.stop_reason: str | None = None  # why run() ended (STOP_REASONS)

    def candidates(self) -> np.ndarray:
        """Joints that may break now (M,) bool."""
        return fracture_candidates(self.state, self.lam, [o.vertex for o in self.openings])

    def _stretch(self, target: int, fracture_on: bool,
                 final_sample: bool = False) -> tuple[int, int, float]:
        """One call of the compiled loop from the current step to global step target, its
        samples appended as a segment (without full_history: times and curvature only, the other
        arrays one row of scratch); final_sample: no steps, only a sample of the state as it is.
        Returns (status, vertex, stress)."""
        state, dt = self.state, self.dt
        m = state.n_vertices
        every = 1 if final_sample else self.sample_every
        hist = kernels.history_buffers((target - self.step) // every + 2, m, self.full_history)
        ring = (self.ring, self.ring_sum, self.ring_info)
        if fracture_on:
            rule = kernels.fracture_rule(self.candidates(), 1.0 / self.strength ** 2, self.code,
                                         state.material, *ring)
        else:
            rule = kernels.no_fracture(m)._replace(ring=ring[0], ring_sum=ring[1], ring_info=ring[2])
        opening_time = float(max(self.opening_time, dt))
        if self.openings:
            cracks = kernels.openings(np.array([[o.vertex, o.end_step] for o in self.openings]),
                                      np.array([o.moments for o in self.openings]),
                                      np.array([o.state for o in self.openings]), opening_time)
        else:
            cracks = kernels.no_openings()._replace(opening_time=opening_time)
        fixed = (*state.model.containers(state), kernels.boundary(self.bc), rule, cracks, hist)
        driver = Driver(dt, every, what="cascade")
        call = driver.call(state, lambda clock: (*fixed, clock, self.energy), self.step, target,
                           self.skip_entry and not final_sample)
        self.step = call.step
        for o, row in zip(self.openings, cracks.state):
            o.state = row.copy()
        self.segments.append(_Segment(History(*(a[:call.n_samples] for a in hist[:-1])), len(self.inserts)))
        self.skip_entry = True
        return call.status, call.vertex, call.stress

    def end_step(self, n_steps: int) -> int:
        """The step the run ends at: n_steps, or the cascade window's end where it comes first and
        the run stops there (window_steps)."""
        if self.window_steps is None or self.first_step is None:
            return n_steps
        return min(n_steps, self.first_step + self.window_steps)

    def run(self, n_steps: int, fracture_on: bool, stop_when_done: bool) -> None:
        """Advance to global step n_steps (or the window's end, or until nothing can break any
        more), cracking and splitting."""
        while True:
            # the compiled loop returns every chunk of steps, so that Ctrl-C is seen promptly
            end = self.end_step(n_steps)
            target = min(end, self.step + chunk_steps(self.state.n_vertices))
            status, vertex, stress = self._stretch(target, fracture_on)
            if self.progress is not None:
                self.progress(self.step * self.dt, end * self.dt)
            if status == kernels.STATUS_OK:
                if self.step >= self.end_step(n_steps):
                    self.stop_reason = "duration" if self.step >= n_steps else "cascade window"
                    return
                continue
            if status == kernels.STATUS_STOPPED:
                self._crack(vertex, stress)
            else:
                opening = self.openings.pop(vertex)
                self._split(opening.vertex, float(opening.state[kernels.COH_WORK]), opening.event)
            if stop_when_done and not self.openings and not np.any(self.candidates()):
                self._stretch(self.step, False, final_sample=True)
                self.stop_reason = STOP_NO_JOINT
                return

    def _crack(self, vertex: int, stress: float) -> None:
        """A crack starts at a joint: an event; the split now (paper model) or after the opening time."""
        state, time = self.state, self.step * self.dt
        if not self.events:
            self.kappa_c = float(state.curvature()[vertex])
            self.first_step = self.step
        self.events.append(FractureEvent(time, float(state.arc_length[vertex]), stress,
                                         float(self.strength[vertex]),
                                         int(state.piece_of_vertex()[vertex]), 0.0))
        event = len(self.events) - 1
        if self.opening_time > 0.0:
            self.openings.append(_start_opening(state, vertex, self.step, self.dt,
                                                self.opening_time, event))
            if event == 0:
                self.after_first = self._snapshot()
            return
        self._split(vertex, joint_energy(state, vertex), event)
        if event == 0:
            self.after_first = self._snapshot()

    def _split(self, vertex: int, released: float, event: int) -> None:
        """Cut the rod at a joint (its crack is through), then freeze pieces that came loose."""
        self.state = self.state.split_at(vertex)
        self.strength = np.insert(self.strength, vertex + 1, self.strength[vertex])
        self.ring = np.insert(self.ring, vertex + 1, self.ring[vertex], axis=0)
        self.ring_sum = np.insert(self.ring_sum, vertex + 1, self.ring_sum[vertex])
        self.inserts.append(vertex + 1)
        for o in self.openings:
            if o.vertex > vertex:
                o.vertex += 1
        for k, e in enumerate(self.events):  # the new gap is link `vertex`: later links shift
            if e.link >= vertex:
                self.events[k] = replace(e, link=e.link + 1)
        self.bc = _assemble_at(self.state, self.boundary, self.step * self.dt)
        self.events[event] = replace(self.events[event], released_energy=max(float(released), 0.0),
                                     link=vertex)
        if self.freeze_fragments:
            self.frozen_kinetic += _freeze_loose_pieces(self.state, self.bc)

    def cut_openings(self) -> None:
        """Cut every crack still running through its section (the run's end)."""
        for opening in list(self.openings):
            self.openings.remove(opening)
            self._split(opening.vertex, float(opening.state[kernels.COH_WORK]), opening.event)

    def _snapshot(self) -> "_CascadeRun":
        """A copy of this run just after the first crack started, for the companion run behind C."""
        twin = copy.copy(self)
        twin.state = self.state.copy()
        twin.bc = _assemble_at(twin.state, self.boundary, self.step * self.dt)
        twin.strength = self.strength.copy()
        twin.ring, twin.ring_sum, twin.ring_info = (self.ring.copy(), self.ring_sum.copy(),
                                                    self.ring_info.copy())
        twin.energy = np.zeros(kernels.N_ENERGY)
        twin.segments, twin.inserts, twin.events = [], [], list(self.events)
        twin.openings = [_Opening(o.vertex, o.start_step, o.end_step, o.moments.copy(),
                                  o.state.copy(), o.event) for o in self.openings]
        twin.after_first = None
        twin.window_steps = None  # the companion run goes on to the bending waves' arrival
        twin.progress = None  # the companion run behind C reports nothing
        twin.skip_entry = True
        return twin

    def history(self) -> History:
        """The sampled history in the final vertex layout."""
        return _merge(self.segments, self.inserts, self.state.n_vertices)

    def curvature_history(self) -> np.ndarray:
        """The sampled curvature (S, M) [1/m] in the final vertex layout (history().curvature
        without the other fields)."""
        n_final = self.state.n_vertices
        return np.concatenate([
            seg.history.curvature[:, _final_index_maps(self.inserts, n_final, seg.n_inserts)[0]]
            for seg in self.segments])


def run_cascade(rod: Rod, boundary, sigma_c, min_fragment_length: float, *,
                criterion: str = "paper", duration: float = CASCADE_WINDOW, dt: float | None = None,
                sample_interval: float | None = 1e-5, freeze_fragments: bool = True,
                strength_disorder: float = 0.0, seed: int | None = None, stop_when_done: bool = True,
                fracture_model: "str | FractureModel | None" = None,
                measure_C: bool = True, weibull_modulus: float | None = None,
                progress: Callable[[float, float], None] | None = None,
                strengths: np.ndarray | None = None, cascade_window: float = CASCADE_WINDOW,
                stop_at_window: bool = False, rod_model: "str | RodModel | None" = None) -> CascadeResult:
    """Run the cascade from a loaded rod (copied) under its boundary conditions.

    sigma_c: critical stress [Pa] (float, or "replay": the rod's own peak stress, so that it
    breaks at t = 0 where it is most stressed, as in the paper's simulations); min_fragment_length
    lambda [m]; strength_disorder: relative spread of sigma_c along the rod, or weibull_modulus m:
    Weibull joint strengths whose weakest is Weibull with scale sigma_c (strength.py; both
    reproducible with seed; shape disorder is applied to the equilibrium before:
    imperfect_equilibrium); dt [s] defaults to the rod
    model's (RodModel.resolve); fracture_model: "dynamic" (default: incubation-time criterion, a
    crack takes 2 r / crack speed to cut the section), "paper" (instantaneous) or a
    fracture.FractureModel (see fracture.py, section 3). Runs until no joint can break any more
    (stop_when_done) or for duration [s]; cracks still opening at the end are cut then.
    progress(time, duration) [s], if given, is called as the cascade starts and after each call
    of the compiled loop (a chunk of steps, see dynamics.chunk_steps). strengths: the joints'
    critical stresses (M,) [Pa] drawn already at the scale sigma_c (joint_strengths; the
    weakest-link fracture point was found with them), used as they are; strength_disorder,
    weibull_modulus and seed then only say how they were drawn.

    The cascade is what breaks within cascade_window [s] after the first crack (cracks started
    up to then): its events and fragments; the cracks after it, where the run goes on, are the
    result's late_fractures and cut no fragment. stop_at_window: the run ends at the window's end
    (duration then only bounds the wait for a first crack); else it lasts duration.

    rod_model: the rod model the cascade runs in (rods.rod_model; None: the rod's own). A rod of
    another model is taken over first (RodModel.adopt: its state mapped and brought to
    equilibrium in this model under the boundary conditions); dt then defaults to this model's.
    """
    code = criterion_code(criterion)
    criterion = criterion_name(code)
    model = make_fracture_model(fracture_model)
    lam = require_nonnegative("min_fragment_length", min_fragment_length, "m")
    if lam >= rod.material.length:
        raise ParameterError(f"min_fragment_length must be in [0, length = {rod.material.length:g} m), got {lam:g} m")
    rods = rod.model if rod_model is None else rod_model_of(rod_model)
    if dt is None:
        dt = rods.resolve(rod.material, lam, rod.n_elements, None, model, warn=False).dt
    rod = rods.adopt(rod, boundary)
    dt = check_time_step(rod, dt)
    duration = require_positive("duration", duration, "s")
    cascade_window = require_positive("cascade_window", cascade_window, "s")
    strength_disorder, weibull_modulus = check_strength_options(strength_disorder, weibull_modulus)
    if strengths is not None:
        strengths = _given_strengths(strengths, rod.n_vertices)
        if isinstance(sigma_c, str):
            raise ParameterError("strengths go with a critical stress sigma_c, not with 'replay' (which scales them)")
    n_steps = int(round(duration / dt))
    sample_every = sample_steps(dt, n_steps, sample_interval)
    check_plan(cascade_plan(rod.material, rod.n_vertices, dt, duration, sample_interval, model, lam, measure_C))
    rng = np.random.default_rng(check_seed(seed))
    mat = rod.material

    state = rod.copy()
    initial = state.copy()
    bc = _assemble_at(state, boundary, 0.0)
    impose_boundary_velocities(state, bc)
    stresses = joint_stresses(state, bc, mat, criterion)
    if isinstance(sigma_c, str):
        if sigma_c != "replay":
            raise ParameterError(f"sigma_c must be a stress in Pa or 'replay', got {sigma_c!r}")
        relative = _strengths(state, 1.0, strength_disorder, weibull_modulus, rng)
        ok = fracture_candidates(state, lam)
        if not np.any(ok):
            raise ParameterError(f"min_fragment_length must be < L / 2 = {mat.length / 2:g} m for the rod to break at all, got {lam:g} m")
        nominal = float(np.max(np.where(ok, stresses / relative, 0.0)))
        strength = nominal * relative * (1.0 - BREAK_MARGIN)
    else:
        nominal = require_positive("sigma_c", sigma_c, "Pa")
        strength = (_strengths(state, nominal, strength_disorder, weibull_modulus, rng) if strengths is None
                    else strengths)

    run = _CascadeRun(state, boundary, strength, lam, code, dt, sample_every,
                      model.opening_time(mat), freeze_fragments, model.averaging_time(), stresses,
                      progress)
    window_steps = int(round(cascade_window / dt))
    run.window_steps = window_steps if stop_at_window else None
    if progress is not None:
        progress(0.0, n_steps * dt)
    run.run(n_steps, True, stop_when_done)
    run.cut_openings()
    history = run.history()
    stress_hist = stress_profile(history.curvature, history.twist_density, mat, criterion)
    state = run.state
    ratios = (binary_fracture_ratio(run.after_first) if measure_C and run.after_first is not None
              else (None, None))
    counted, late = window_events(run.events, run.first_step, window_steps, dt)
    return CascadeResult(
        **vars(history), C=ratios[0], C_peak=ratios[1], late_fractures=late,
        events=counted, fragment_lengths=counted_pieces(state, late), stress=stress_hist,
        arc_length=state.arc_length, kappa_c=run.kappa_c, sigma_c=nominal,
        min_fragment_length=lam, initial=initial, final=state,
        frozen_kinetic_energy=run.frozen_kinetic, criterion=criterion,
        settings=CascadeSettings(
            dt=dt, duration=duration, freeze_fragments=freeze_fragments,
            strength_disorder=strength_disorder, weibull_modulus=weibull_modulus, seed=seed,
            n_elements=int(rod.n_elements), cascade_window=cascade_window, stop_at_window=stop_at_window,
            rod_model=state.model.name, stop_reason=run.stop_reason, stop_time=run.step * dt,
            edges_per_lambda=lam * rod.n_elements / mat.length, **model.summary(mat)))


def window_events(events: list[FractureEvent], first_step: int | None, window_steps: int,
                  dt: float) -> tuple[list[FractureEvent], list[FractureEvent]]:
    """(the cascade's events: started within window_steps steps of dt [s] after the first crack's
    step, the late fractures: those after), in the order they came."""
    if first_step is None:
        return list(events), []
    last = (first_step + window_steps) * dt * (1.0 + 1e-12)
    return ([e for e in events if e.time <= last], [e for e in events if e.time > last])


def counted_pieces(state: Rod, late: list[FractureEvent]) -> np.ndarray:
    """Rest length of every fragment the counted cracks cut (P,) [m]: the final rod's pieces
    joined again across the gaps of the late fractures."""
    if not late:
        return state.piece_lengths()
    s, late_gaps = state.arc_length, {e.link for e in late}
    lengths, start = [], 0
    for first, last in state.pieces():
        if last in late_gaps:  # the gap link `last` joins this piece to the next
            continue
        lengths.append(s[last] - s[start])
        start = last + 1
    return np.array(lengths)


def _given_strengths(strengths, n_vertices: int) -> np.ndarray:
    """Per-vertex critical stresses (M,) [Pa] as given to run_cascade, checked: M values > 0 (inf: unbreakable)."""
    out = np.array(strengths, dtype=float)
    if out.shape != (n_vertices,) or not np.all(out > 0.0):
        raise ParameterError(f"strengths must be {n_vertices} critical stresses > 0 Pa (one per vertex), "
                             f"got shape {out.shape}")
    return out


def release_cut(rod: Rod, boundary, vertex: int, duration: float, dt: float,
                sample_every: int, opening_time: float) -> tuple[History, Rod]:
    """A crack started at a joint at t = 0 and no other: the rod (copied) under its boundary
    conditions for duration [s] in steps of dt [s], the crack cutting the section over
    opening_time [s] (0: at once, the paper's rule) as a cascade's first crack does. Returns the
    History (samples every sample_every steps, the final vertex layout) and the final rod."""
    n_steps = max(1, int(round(require_positive("duration", duration, "s") / dt)))
    check_plan(RunPlan("the release", rod.n_vertices, 1, dt, duration, n_steps, n_steps // sample_every + 1,
                       stress_history=False, opening_time=opening_time))  # bounded before it grows
    state = rod.copy()
    run = _CascadeRun(state, boundary, np.full(state.n_vertices, np.inf), 0.0, criterion_code("paper"),
                      dt, sample_every, require_nonnegative("opening_time", opening_time, "s"), False)
    run._crack(int(vertex), 0.0)
    run.run(n_steps, False, False)
    run.cut_openings()
    return run.history(), run.state


def binary_fracture_ratio(run: _CascadeRun) -> tuple[float, float]:
    """(C, C_peak) from a run just after its first crack started. C: max curvature at joints where a second crack would be admissible, over the time the
    bending waves at k_0 = 2 pi / lambda take to reach the held ends, without further fracture.
    With an incubation time the curvature is averaged over it first, as the criterion averages
    the stress (before the crack the rod was at rest, so the window is padded with the start)."""
    state, lam, first = run.state, run.lam, run.events[0]
    s = state.arc_length
    distance = max(first.position - s[0], s[-1] - first.position)
    wave_lambda = lam if lam > 0 else 2 * float(np.min(state.rest_lengths[state.link_on]))
    t_arrive = theory.bending_packet_time(state.material, wave_lambda, distance)
    n_steps = max(1, int(round(t_arrive / run.dt)))
    probe = run._snapshot()
    # every step, unless the curvature history (M floats a sample; only it is recorded) would
    # pass C_HISTORY_BYTES; then every k-th step, k at most a tenth of the averaging window
    window = run.ring.shape[1]
    probe.sample_every = companion_every(n_steps, state.n_vertices, window)
    probe.full_history = False
    probe.run(run.step + n_steps, False, False)
    curvature = probe.curvature_history()
    ok = fracture_candidates(probe.state, lam, [o.vertex for o in probe.openings])
    if not np.any(ok) or curvature.size == 0:
        return float("nan"), float("nan")
    peak = float(np.max(curvature[:, ok]) / run.kappa_c)
    if window > 1:
        samples = max(1, int(round(window / probe.sample_every)))
        return float(np.max(trailing_mean(curvature[:, ok], samples)) / run.kappa_c), peak
    return peak, peak


def trailing_mean(history: np.ndarray, window: int) -> np.ndarray:
    """Mean over the last `window` samples along axis 0 (S, ...), the first sample repeated before the start."""
    padded = np.concatenate([np.repeat(history[:1], window - 1, axis=0), history])
    total = np.cumsum(padded, axis=0)
    total = np.concatenate([np.zeros_like(total[:1]), total])
    return (total[window:] - total[:-window]) / window


def check_seed(seed) -> int | None:
    """A seed for numpy's generators: None or an integer in [0, 2^63)."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2 ** 63:
        raise ParameterError(f"seed must be an integer in [0, 2^63), got {seed!r}")
    return int(seed)

