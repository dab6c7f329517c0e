"""The dynamic fracture cascade: damped Kirchhoff dynamics with the fracture rule (paper, Model).

A rod on the point of fracture breaks where its stress reaches sigma_c; bending and twist waves
run from the new free ends and further fractures follow wherever the stress reaches sigma_c,
never leaving a piece shorter than the minimum fragment length lambda. The compiled loop
(kernels.integrate) runs until a joint breaks; this module splits the rod there,
freezes fragments that have come loose (the paper's choice, optional) and goes on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import kernels, theory
from .boundary import Assembled, assemble
from .dynamics import (SimulationError, _run_arrays, check_time_step, energy_history,
                       impose_boundary_velocities, stable_time_step)
from .fracture import criterion_code, criterion_name, fracture_candidates, stress_profile
from .material import ParameterError, require_nonnegative, require_positive
from .rod import Rod


@dataclass(frozen=True)
class FractureEvent:
    """One fracture: time [s], arc-length position [m], stress and critical stress there [Pa],
    the piece that broke (index along the rod at that time) and the elastic energy the crack
    released [J] (bending and twist energy of the broken joint, never negative)."""

    time: float
    position: float
    stress: float
    critical_stress: float
    piece: int
    released_energy: float

    def as_dict(self) -> dict:
        """JSON-ready fields with units in the names."""
        return {"time_s": self.time, "position_m": self.position, "stress_pa": self.stress,
                "critical_stress_pa": self.critical_stress, "piece": self.piece,
                "released_energy_j": self.released_energy}


@dataclass
class CascadeResult:
    """A cascade: fracture events, fragments, and the sampled history in the final vertex layout.

    times (S,) [s]; positions (S, M, 3) [m]; twist (S, M-1) [rad] (NaN on cracks before they
    opened); curvature, twist_density, stress (S, M) [1/m, rad/m, Pa];
    energies (S, 6) [J] in dynamics.ENERGY_NAMES order; arc_length (M,) [m] of the final vertices.
    kappa_c [1/m] and sigma_c [Pa] are the curvature and critical stress of the first fracture;
    C = max curvature after it / kappa_c (paper, text before Eq. 7) is computed when first asked
    for, by a companion run from the moment of the first fracture with no further cracks.
    """

    events: list[FractureEvent]
    fragment_lengths: np.ndarray
    times: np.ndarray
    positions: np.ndarray
    twist: np.ndarray
    curvature: np.ndarray
    twist_density: np.ndarray
    stress: np.ndarray
    energies: np.ndarray
    arc_length: np.ndarray
    kappa_c: float
    sigma_c: float
    min_fragment_length: float
    initial: Rod
    final: Rod
    frozen_kinetic_energy: float = 0.0
    criterion: str = "paper"
    settings: dict = field(default_factory=dict)
    after_first_fracture: tuple | None = None

    @cached_property
    def C(self) -> float | None:
        """max curvature after the first fracture / kappa_c, before the bending waves reach the held ends."""
        if self.after_first_fracture is None:
            return None
        return _post_fracture_curvature_ratio(*self.after_first_fracture)

    @property
    def n_fragments(self) -> int:
        """Number of pieces at the end."""
        return int(self.fragment_lengths.size)

    @property
    def released_energy(self) -> float:
        """Elastic energy released by all cracks [J]."""
        return float(sum(e.released_energy for e in self.events))

    def energy(self, name: str) -> np.ndarray:
        """One energy history (S,) [J] by name (dynamics.energy_history)."""
        return energy_history(self.energies, name)

    def summary(self) -> dict:
        """JSON-ready summary: n_fragments, fragment_lengths_m, events, kappa_c_per_m, sigma_c_pa, C."""
        return {"n_fragments": self.n_fragments,
                "fragment_lengths_m": [float(x) for x in self.fragment_lengths],
                "events": [e.as_dict() for e in self.events],
                "kappa_c_per_m": self.kappa_c, "sigma_c_pa": self.sigma_c,
                "C": self.C, "min_fragment_length_m": self.min_fragment_length,
                "end_distance_m": self.settings.get("end_distance"),
                "twist_rad": self.settings.get("twist"), "criterion": self.criterion}


@dataclass
class _Segment:
    """History of the run between two fractures, in that stretch's vertex layout."""

    times: np.ndarray
    positions: np.ndarray
    twist: np.ndarray
    curvature: np.ndarray
    twist_density: np.ndarray
    energies: np.ndarray
    n_inserts: int


def strength_profile(n_vertices: int, sigma_c: float, disorder: float,
                     rng: np.random.Generator) -> np.ndarray:
    """Critical stress at each vertex (M,) [Pa]: sigma_c (1 + disorder xi), xi standard normal, floored at sigma_c / 10."""
    if disorder == 0.0:
        return np.full(n_vertices, sigma_c)
    return sigma_c * np.maximum(1.0 + disorder * rng.standard_normal(n_vertices), 0.1)


def perturb_shape(rod: Rod, amplitude: float, rng: np.random.Generator) -> None:
    """Move the vertices not next to an end by amplitude [m] times standard normal numbers (in place)."""
    if amplitude > 0.0:
        rod.positions[2:-2] += amplitude * rng.standard_normal(rod.positions[2:-2].shape)
        rod.update_frames()


def joint_stresses(rod: Rod, boundary, material, criterion: str) -> np.ndarray:
    """Effective stress at every vertex of a rod as it is (M,) [Pa]."""
    from .dynamics import twist_density

    return stress_profile(rod.curvature(), twist_density(rod, boundary), material, criterion)


def joint_energy(rod: Rod, vertex: int) -> float:
    """Bending plus twist energy stored at one joint, EI |kb|^2 / l + GJ m^2 / l [J]."""
    mat = rod.material
    vor = rod.rest_lengths[vertex - 1] + rod.rest_lengths[vertex]
    kb2 = float(np.sum(rod.curvature_binormal[vertex] ** 2))
    m = rod.twist[vertex] - rod.twist[vertex - 1] + rod.reference_twist[vertex]
    return (mat.bending_stiffness * kb2 + mat.twist_stiffness * m * m) / vor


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


def _merge(segments: list[_Segment], inserts: list[int], n_final: int) -> dict:
    """Concatenate the stretches' histories in the final vertex layout."""
    out = {k: [] for k in ("times", "positions", "twist", "curvature", "twist_density", "energies")}
    for seg in segments:
        vmap, lmap = _final_index_maps(inserts, n_final, seg.n_inserts)
        out["times"].append(seg.times)
        out["energies"].append(seg.energies)
        out["positions"].append(seg.positions[:, vmap])
        out["curvature"].append(seg.curvature[:, vmap])
        out["twist_density"].append(seg.twist_density[:, vmap])
        twist = seg.twist[:, np.maximum(lmap, 0)]
        twist[:, lmap < 0] = np.nan
        out["twist"].append(twist)
    return {k: np.concatenate(v) for k, v in out.items()}


def _run_stretch(state: Rod, bc: Assembled, sigma_c: np.ndarray, min_length: float, code: int,
                 t0: float, dt: float, step: int, n_steps: int, sample_every: int,
                 skip_entry: bool, energy: np.ndarray, fracture_on: bool, n_inserts: int):
    """One call of the compiled loop; returns (status, step, vertex, stress, segment)."""
    m, n_links = state.n_vertices, state.n_links
    n_out = (n_steps - step) // sample_every + 2
    out = (np.zeros(n_out), np.zeros((n_out, m, 3)), np.zeros((n_out, n_links)),
           np.zeros((n_out, m)), np.zeros((n_out, m)), np.zeros((n_out, kernels.N_ENERGY)))
    mat = state.material
    status, step, got, vertex, stress = kernels.integrate(
        *_run_arrays(state, bc), t0, dt, step, n_steps, sample_every, 100, *out, skip_entry,
        energy, fracture_on, fracture_candidates(state, min_length), 1.0 / sigma_c ** 2, code,
        mat.youngs_modulus, mat.shear_modulus, mat.radius)
    if status not in (kernels.STATUS_OK, kernels.STATUS_STOPPED):
        raise SimulationError(
            f"cascade blew up at step {step} (t = {t0 + step * dt:.6g} s); reduce dt (now "
            f"{dt:.3g} s, stability limit {stable_time_step(state):.3g} s)")
    segment = _Segment(*(a[:got] for a in out), n_inserts=n_inserts)
    return status, step, int(vertex), float(stress), segment


def _assemble_at(state: Rod, boundary, time: float) -> Assembled:
    """Boundary arrays for the rod as it is now, stage angles advanced to time [s]."""
    bc = assemble(state, boundary)
    bc.stage_angle += bc.stage_rate * time
    return bc


def run_cascade(rod: Rod, boundary, sigma_c, min_fragment_length: float, *,
                criterion: str = "paper", duration: float = 2e-3, dt: float = 1e-6,
                sample_interval: float | None = 1e-5, freeze_fragments: bool = True,
                strength_disorder: float = 0.0, shape_disorder: float = 0.0,
                seed: int | None = None,
                stop_when_done: bool = True) -> CascadeResult:
    """Run the cascade from a loaded rod (copied) under its boundary conditions.

    sigma_c: critical stress [Pa] (float, or "replay": the rod's own peak stress, so that it
    breaks at t = 0 where it is most stressed, as in the paper's simulations); min_fragment_length
    lambda [m]; strength_disorder: relative spread of sigma_c along the rod; shape_disorder: [m]
    of random vertex displacement; seed makes both reproducible. Runs until no joint can break
    any more (stop_when_done) or for duration [s].
    """
    code = criterion_code(criterion)
    criterion = criterion_name(code)
    lam = require_nonnegative("min_fragment_length", min_fragment_length, "m")
    if lam >= rod.material.length:
        raise ParameterError(f"min_fragment_length must be in [0, length = {rod.material.length:g} m), got {lam:g} m")
    dt = check_time_step(rod, dt)
    duration = require_positive("duration", duration, "s")
    strength_disorder = require_nonnegative("strength_disorder", strength_disorder)
    shape_disorder = require_nonnegative("shape_disorder", shape_disorder, "m")
    n_steps = int(round(duration / dt))
    sample_every = 1 if sample_interval is None else max(
        1, int(round(require_positive("sample_interval", sample_interval, "s") / dt)))
    rng = np.random.default_rng(seed)
    mat = rod.material

    state = rod.copy()
    perturb_shape(state, shape_disorder, rng)
    initial = state.copy()
    bc = _assemble_at(state, boundary, 0.0)
    impose_boundary_velocities(state, bc)
    stresses = joint_stresses(state, bc, mat, criterion)
    if isinstance(sigma_c, str):
        if sigma_c != "replay":
            raise ParameterError(f"sigma_c must be a stress in Pa or 'replay', got {sigma_c!r}")
        relative = strength_profile(state.n_vertices, 1.0, strength_disorder, rng)
        ok = fracture_candidates(state, lam)
        if not np.any(ok):
            raise ParameterError(f"min_fragment_length must be < L / 2 = {mat.length / 2:g} m for the rod to break at all, got {lam:g} m")
        nominal = float(np.max(np.where(ok, stresses / relative, 0.0)))
        strength = nominal * relative * (1.0 - 1e-12)
    else:
        nominal = require_positive("sigma_c", sigma_c, "Pa")
        strength = strength_profile(state.n_vertices, nominal, strength_disorder, rng)

    energy = np.zeros(kernels.N_ENERGY)
    segments: list[_Segment] = []
    events: list[FractureEvent] = []
    inserts: list[int] = []
    frozen_kinetic = 0.0
    kappa_c, after_first = float("nan"), None
    step, skip_entry = 0, False
    while True:
        status, step, vertex, stress, segment = _run_stretch(
            state, bc, strength, lam, code, 0.0, dt, step, n_steps, sample_every, skip_entry,
            energy, True, len(inserts))
        segments.append(segment)
        if status == kernels.STATUS_OK:
            break
        time = step * dt
        piece = int(state.piece_of_vertex()[vertex])
        if not events:
            kappa_c = float(state.curvature()[vertex])
        position = float(state.arc_length[vertex])
        critical = float(strength[vertex])
        released = joint_energy(state, vertex)
        state = state.split_at(vertex)
        strength = np.insert(strength, vertex + 1, strength[vertex])
        inserts.append(vertex + 1)
        bc = _assemble_at(state, boundary, time)
        events.append(FractureEvent(time, position, stress, critical, piece, float(released)))
        if len(events) == 1:
            after_first = (state.copy(), bc, kappa_c, position, lam, code, time, dt, strength)
        if freeze_fragments:
            frozen_kinetic += _freeze_loose_pieces(state, bc)
        skip_entry = True
        if stop_when_done and not np.any(fracture_candidates(state, lam)):
            segments.append(_run_stretch(state, bc, strength, lam, code, 0.0, dt, step, step, 1,
                                         False, energy, False, len(inserts))[4])
            break

    history = _merge(segments, inserts, state.n_vertices)
    stress_hist = stress_profile(history["curvature"], history["twist_density"], mat, criterion)
    return CascadeResult(
        events=events, fragment_lengths=state.piece_lengths(), stress=stress_hist,
        arc_length=state.arc_length, kappa_c=kappa_c, sigma_c=nominal,
        min_fragment_length=lam, initial=initial, final=state,
        frozen_kinetic_energy=frozen_kinetic, criterion=criterion,
        settings={"dt": dt, "duration": duration, "freeze_fragments": freeze_fragments,
                  "strength_disorder": strength_disorder, "shape_disorder": shape_disorder,
                  "seed": seed},
        after_first_fracture=after_first, **history)


def _post_fracture_curvature_ratio(state: Rod, bc: Assembled, kappa_c: float, crack: float,
                                   lam: float, code: int, time: float, dt: float,
                                   strength: np.ndarray) -> float:
    """C: max curvature at joints where a second crack would be admissible, over the time the
    bending waves at k_0 = 2 pi / lambda take to reach the held ends, without further fracture."""
    probe = state.copy()
    s = probe.arc_length
    distance = max(crack - s[0], s[-1] - crack)
    wave_lambda = lam if lam > 0 else 2 * float(np.min(probe.rest_lengths[probe.link_on]))
    t_arrive = theory.bending_packet_time(probe.material, wave_lambda, distance)
    n_steps = max(1, int(round(t_arrive / dt)))
    bc = _assemble_at(probe, bc.conditions, time)
    _, _, _, _, seg = _run_stretch(probe, bc, strength, lam, code, time, dt, 0, n_steps, 1,
                                   True, np.zeros(kernels.N_ENERGY), False, 0)
    ok = fracture_candidates(state, lam)
    if not np.any(ok) or seg.curvature.size == 0:
        return float("nan")
    return float(np.max(seg.curvature[:, ok]) / kappa_c)


def _lambda(material, min_fragment_length: float | None) -> float:
    """lambda [m]: the argument, else the material's min_fragment_length."""
    if min_fragment_length is None:
        if material.min_fragment_length is None:
            raise ParameterError("min_fragment_length must be given (>= 0 m): the material has none")
        return material.min_fragment_length
    return min_fragment_length


def replay(material, end_distance: float, twist: float = 0.0, *,
           min_fragment_length: float | None = None, n_elements: int = 50,
           criterion: str = "paper", **options) -> CascadeResult:
    """Replay an experiment: the rod twisted by Tw [rad] broke at end distance D [m]; its
    equilibrium there is on the point of fracture (sigma_c = its peak stress, the paper's
    simulations). options go to run_cascade (duration, dt, seed, disorder, ...)."""
    from .statics import loaded_equilibrium

    lam = _lambda(material, min_fragment_length)
    eq = loaded_equilibrium(material, end_distance, twist, n_elements=n_elements, criterion=criterion)
    result = run_cascade(eq.rod, eq.boundary, "replay", lam, criterion=criterion, **options)
    result.settings.update(end_distance=eq.end_distance, twist=twist, mode="replay")
    return result


def predict(material, twist: float = 0.0, *, critical_stress: float | None = None,
            min_fragment_length: float | None = None, n_elements: int = 50,
            criterion: str = "paper", **options) -> CascadeResult:
    """Predict an experiment: twist by Tw [rad], bend quasi-statically until the peak stress
    reaches sigma_c [Pa] (default the material's critical_stress), then the cascade."""
    from .statics import fracture_end_distance

    lam = _lambda(material, min_fragment_length)
    end_distance, eq = fracture_end_distance(material, critical_stress, twist, criterion=criterion,
                                             n_elements=n_elements)
    result = run_cascade(eq.rod, eq.boundary, "replay", lam, criterion=criterion, **options)
    result.settings.update(end_distance=end_distance, twist=twist, mode="predict")
    return result
