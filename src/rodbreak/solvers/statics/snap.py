"""Following a loss of stability: kick along the unstable mode, damped dynamics (explicit, or
implicit on fine meshes) until the rod settles, then Newton."""

from __future__ import annotations

import math

import numpy as np

from ..dynamics import SimulationError, simulate, stable_time_step
from .hessian import BANDWIDTH, deinterleave, interleave, n_dofs
from ...model.material import Material
from ...rods.der.rod import Rod

from .equilibrium import Equilibrium, _solve, _store
from .newton import (MAX_STEP_POSITION, _BandedLU, _Point, _escape_step, _is_positive_definite, _move,
                     _step_size, _symmetric_band, _upper_symmetric)
from .problem import StaticsError, _Problem, _State, boundary_conditions


SNAP_KICK = 0.02             # the perturbation that starts a snap, as an amplitude along the unstable mode / L
SNAP_DT = 0.8                # time step of the snap dynamics / dynamics.stable_time_step
SNAP_CHUNK = 500             # Verlet steps between the velocity updates of the artificial damping
SNAP_DAMPING = 1.0           # its rate after the kinetic-energy peak / lowest bending frequency
SNAP_KINETIC = 1e-2          # Newton polishes once the kinetic energy is below this fraction of its peak
SNAP_POLISH_EVERY = 4        # ... every this many chunks
SNAP_POLISH_ITER = 30        # Newton iterations a polish may take
SNAP_PERIODS = 40            # longest snap, in periods of the lowest bending mode
SNAP_EXPLICIT_ELEMENTS = 100 # snaps on meshes up to this size run dynamics.simulate, finer ones implicitly
SNAP_IMPLICIT_DT = 0.05      # largest implicit time step, times 1 / omega_1
SNAP_IMPLICIT_ENERGY = 1e-2  # rise of kinetic plus elastic energy an implicit step may make / kinetic energy
SNAP_IMPLICIT_STEPS = 20000  # most implicit steps (tried ones included) of one snap


def _unstable_mode(problem: _Problem, point: _Point) -> np.ndarray | None:
    """The softest mode of the symmetric Hessian as a DOF vector (4M-1,) [m, rad] with its largest
    vertex displacement 1 m, signed downhill; None where the Hessian is positive definite."""
    upper = _symmetric_band(problem, point)
    if _is_positive_definite(upper):
        return None
    step = _escape_step(problem, point, upper)
    positions = np.max(np.abs(np.delete(step, np.s_[3::4])))
    return step / positions if positions > 0.0 else None


def _kick(problem: _Problem, point: _Point, rod: Rod) -> None:
    """Set the rod's velocities (in place) to grow along the unstable mode from an amplitude of
    SNAP_KICK L at its own rate sigma (H phi = -sigma^2 M phi along it, at least 0.1 times the lowest
    bending frequency): the small perturbation that starts a slow experiment's snap."""
    mode = _unstable_mode(problem, point)
    if mode is None:
        return
    dx = np.empty_like(rod.positions)
    dtheta = np.empty_like(rod.twist)
    deinterleave(mode, dx, dtheta)
    band = _upper_symmetric(problem.hessian(point.state))
    curvature = float(mode @ _symmetric_product(band, mode))       # phi^T H phi [N m]
    inertia = float(np.sum(rod.vertex_mass[:, None] * dx ** 2) + np.sum(rod.link_inertia * dtheta ** 2))
    rate = max(math.sqrt(max(-curvature, 0.0) / inertia),
               0.1 * problem.material.bending_mode_frequency(1))
    speed = SNAP_KICK * problem.material.length * rate
    rod.velocities[:] = speed * dx
    rod.twist_rate[:] = speed * dtheta


def _symmetric_product(upper: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """A symmetric band matrix in upper layout (BANDWIDTH + 1, N) times a vector (N,)."""
    n = vector.size
    out = upper[BANDWIDTH] * vector
    for k in range(1, BANDWIDTH + 1):
        row = upper[BANDWIDTH - k, k:]          # entries (c - k, c)
        out[:n - k] += row * vector[k:]
        out[k:] += row * vector[:n - k]
    return out


def _snap(material: Material, twist: float, end_distance: float, rod: Rod, solve: dict,
          conditions: tuple | None = None) -> Equilibrium:
    """The stable state the rod snaps to at end_distance [m] from where its branch was lost (rod:
    the unstable equilibrium the branch continues into, or the state Newton reached), as a slow
    experiment finds it. Kicked along the unstable mode (_kick), the rod moves under its own
    dynamics with its ends held as in statics (conditions: statics_boundary's; None: the hinged
    stages at Tw) until the kinetic energy has passed its peak; from then
    on an artificial viscous damping of SNAP_DAMPING times the lowest bending frequency omega_1
    is added; once the kinetic energy is below SNAP_KINETIC of its peak, Newton polishes the state
    (no restarts), accepted where it converges to a stable equilibrium. The dynamics is
    dynamics.simulate (velocities scaled down every SNAP_CHUNK steps for the damping) up to
    SNAP_EXPLICIT_ELEMENTS elements; on finer meshes, where the explicit step (~h^2) would make a
    snap cost hours, the same equations of motion integrated implicitly (_implicit_motion).
    StaticsError if no stable state is found within SNAP_PERIODS periods 2 pi / omega_1."""
    boundary = boundary_conditions(twist) if conditions is None else conditions
    problem = _Problem.build(rod, boundary)
    rod = rod.copy()
    rod.velocities[:] = 0.0
    rod.twist_rate[:] = 0.0
    _kick(problem, _Point.at(problem, _State.of_rod(rod)), rod)
    motion = _explicit_motion if rod.n_links <= SNAP_EXPLICIT_ELEMENTS else _implicit_motion
    polishes = 0
    for state in motion(problem, rod, boundary):
        polishes += 1
        if polishes % SNAP_POLISH_EVERY != 1:
            continue
        trial = state.copy()
        trial.velocities[:] = 0.0
        trial.twist_rate[:] = 0.0
        try:
            eq = _solve(trial, end_distance, twist, solve["tol"], SNAP_POLISH_ITER,
                        solve["criterion"], escapes=0, conditions=conditions)
        except StaticsError:
            continue
        if eq.stable:
            eq.snapped = True
            return eq
    raise StaticsError(
        f"no stable state found after the loss of stability at end_distance = {end_distance:g} m "
        f"(twist {twist:g} rad): the damped dynamics did not settle within {SNAP_PERIODS} periods "
        "of the lowest bending mode")


class _Settling:
    """Kinetic-energy bookkeeping of a snap: undamped until the kinetic energy has passed its peak
    (fallen below half of it), then damped; settled once below SNAP_KINETIC of the peak."""

    def __init__(self):
        self.peak = 0.0
        self.damped = False

    def update(self, kinetic: float) -> bool:
        """Record the kinetic energy [J]; True once the motion has settled enough to polish."""
        self.peak = max(self.peak, kinetic)
        self.damped = self.damped or kinetic < 0.5 * self.peak
        return self.damped and kinetic <= SNAP_KINETIC * self.peak


def _explicit_motion(problem: _Problem, rod: Rod, boundary: tuple):
    """Rods along the damped snap, from dynamics.simulate in chunks of
    SNAP_CHUNK steps of SNAP_DT times the stability limit; yields the settled ones."""
    omega = problem.material.bending_mode_frequency(1)
    dt = SNAP_DT * stable_time_step(rod)
    chunk = SNAP_CHUNK * dt
    decay = math.exp(-SNAP_DAMPING * omega * chunk)
    settling = _Settling()
    time = 0.0
    while time < SNAP_PERIODS * 2.0 * math.pi / omega:
        try:
            run = simulate(rod, boundary, n_steps=SNAP_CHUNK, dt=dt, sample_interval=chunk)
        except SimulationError as error:
            raise StaticsError(f"the snap after a loss of stability could not be followed: {error}") from None
        rod = run.final
        time += chunk
        settled = settling.update(float(run.energy("kinetic")[-1]))
        if settling.damped:
            rod.velocities *= decay
            rod.twist_rate *= decay
        if settled:
            yield rod


def _implicit_motion(problem: _Problem, rod: Rod, boundary: tuple):
    """The same damped motion as _explicit_motion, integrated by linearised backward Euler:
    (M / dt^2 + gamma M / dt + H) dq = -g + M v / dt, v <- dq / dt, with the lumped masses M of
    the dynamics (vertex masses, edge polar inertias), the Hessian H of the energy and the
    damping rate gamma (0 before the kinetic-energy peak). dt starts at SNAP_IMPLICIT_DT / omega_1
    (so the bending modes that snap are followed in time) and is halved where a step would raise
    kinetic plus elastic energy by more than SNAP_IMPLICIT_ENERGY times the kinetic energy, or move
    a vertex by more than MAX_STEP_POSITION L (an angle by more than that in rad), and grows back
    by 1.5 per accepted step; backward Euler damps the modes with omega dt >> 1 (the stiff stretch
    and twist waves, which an explicit step must resolve). Yields the settled rods; stops after
    SNAP_PERIODS periods or SNAP_IMPLICIT_STEPS tried steps."""
    omega = problem.material.bending_mode_frequency(1)
    dt_max = SNAP_IMPLICIT_DT / omega
    dt = dt_max
    n = n_dofs(rod.n_vertices)
    mass = np.empty(n)
    interleave(np.repeat(rod.vertex_mass[:, None], 3, axis=1), rod.link_inertia, mass)
    velocity = np.empty(n)
    interleave(rod.velocities, rod.twist_rate, velocity)
    velocity[problem.fixed] = 0.0
    point = _Point.at(problem, _State.of_rod(rod))
    settling = _Settling()
    kinetic = 0.5 * float(mass @ velocity ** 2)
    time = 0.0
    slack = 1e-9 * problem.energy_scale
    for _ in range(SNAP_IMPLICIT_STEPS):
        if time >= SNAP_PERIODS * 2.0 * math.pi / omega:
            return
        gamma = SNAP_DAMPING * omega if settling.damped else 0.0
        band = problem.hessian(point.state)
        band[BANDWIDTH] += mass * (1.0 / dt ** 2 + gamma / dt)
        factors = _BandedLU(band)
        rhs = -point.gradient + mass * velocity / dt
        rhs[problem.fixed] = 0.0
        step = factors.solve(rhs) if factors.ok else None
        if step is not None and np.all(np.isfinite(step)) and _step_size(problem, step) <= MAX_STEP_POSITION:
            trial = _move(problem, point, step)
            new_velocity = step / dt
            new_kinetic = 0.5 * float(mass @ new_velocity ** 2)
            # (a linearised step lengthens edges it turns, to second order: allow a little of that)
            allowed = point.energy + kinetic + SNAP_IMPLICIT_ENERGY * max(kinetic, new_kinetic) + slack
            if math.isfinite(trial.energy) and trial.energy + new_kinetic <= allowed:
                point, velocity, kinetic = trial, new_velocity, new_kinetic
                time += dt
                dt = min(dt_max, 1.5 * dt)
                if settling.update(kinetic):
                    out = rod.copy()
                    _store(out, point.state)
                    deinterleave(velocity, out.velocities, out.twist_rate)
                    yield out
                continue
        dt *= 0.5
        if dt < 1e-6 * dt_max:
            raise StaticsError("the snap after a loss of stability could not be followed: the "
                               "implicit step fell below 1e-6 of its start")

