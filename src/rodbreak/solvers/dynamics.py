"""Plain dynamics of a rod (no fracture) under boundary conditions, through its rod model's
compiled loop and the one driver (solvers.driver).

For the discrete elastic rod (the damped Kirchhoff equations, paper Eq. 1): velocity Verlet for
vertex positions and edge twist angles; the twist damping 4 b rho I omega_3 (Eq. 1b; per edge 2 b
times its polar inertia times d theta / dt) is integrated exactly in two half steps around each
Verlet step. Rotary inertia of bending is neglected (Euler-Bernoulli).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rods.der import kernels
from ..model.boundary import Assembled, assemble
from .history import ENERGY_NAMES, History  # noqa: F401
from ..errors import ParameterError, require_positive
from .resources import HISTORY_LIMIT_BYTES, RunPlan, check_memory, check_plan, dynamics_plan  # noqa: F401
from ..rods.der.rod import Rod
from .driver import (CHUNK_VERTEX_STEPS, Driver, SimulationError, blow_up_message, chunk_steps, sample_steps)  # noqa: F401


def check_history_memory(n_vertices: int, n_samples: int) -> None:
    """ParameterError, before any work, if a cascade's history of n_samples samples of
    n_vertices would pass resources.HISTORY_LIMIT_BYTES while it runs (resources.check_memory)."""
    check_memory(RunPlan("the run", int(n_vertices), 0, 1.0, 1.0, 1, int(n_samples)))


def stable_time_step(rod: Rod) -> float:
    """Largest stable time step [s] of the rod's model (for the discrete elastic rod: min over edges
    of stretch h / c_E, twist h / c_theta, bending h^2 / (2 sqrt(EI / rho A)))."""
    return rod.model.stable_time_step(rod)


def check_time_step(rod: Rod, dt: float) -> float:
    """Validate dt against the stability limit; ParameterError naming the limit and the remedy."""
    dt = require_positive("dt", dt, "s")
    limit = stable_time_step(rod)
    if dt > limit:
        h = float(np.min(rod.rest_lengths[rod.link_on]))
        raise ParameterError(
            f"dt must be <= {limit:.3g} s, the stability limit for edges of {h * 1e3:.3g} mm "
            f"(waves cross one edge in that time); got dt = {dt:.3g} s: use a smaller dt or fewer elements")
    return dt


@dataclass
class DynamicsResult(History):
    """A run of plain dynamics: its History (see history.History), the final rod state, dt [s]
    and n_steps."""

    final: Rod
    dt: float
    n_steps: int


def impose_boundary_velocities(rod: Rod, bc: Assembled) -> None:
    """Make the rod's velocities consistent with the constraints (in place)."""
    kernels.apply_constraints(rod.inertia(), kernels.boundary(bc))


def run_length(rod: Rod, dt: float, duration: float | None, n_steps: int | None,
               sample_interval: "float | str | None", check_every: int) -> tuple[float, int, int, int]:
    """(dt [s], n_steps, sample_every, n_samples) of a run of duration [s] or n_steps steps,
    checked (ParameterError naming the setting); sample_interval as driver.sample_steps."""
    dt = check_time_step(rod, dt)
    if (duration is None) == (n_steps is None):
        raise ParameterError("give exactly one of duration [s] or n_steps")
    if n_steps is None:
        n_steps = int(round(require_positive("duration", duration, "s") / dt))
    if int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    n_steps = int(n_steps)
    sample_every = sample_steps(dt, n_steps, sample_interval)
    if int(check_every) != check_every or check_every < 1:
        raise ParameterError(f"check_every must be an integer >= 1, got {check_every!r}")
    n_samples = check_plan(dynamics_plan(rod.n_vertices, dt, n_steps, sample_every)).n_samples
    return dt, n_steps, sample_every, n_samples


class _Run:
    """One rod of a run of plain dynamics: its copied state and the arrays the compiled loop takes."""

    def __init__(self, rod: Rod, boundary, n_samples: int):
        self.state = rod.copy()
        bc = assemble(self.state, boundary)  # integrate imposes its velocities on entry
        m = self.state.n_vertices
        self.hist = kernels.history_buffers(n_samples, m)
        self.fixed = (*self.state.model.containers(self.state), kernels.boundary(bc), kernels.no_fracture(m),
                      kernels.no_openings())
        self.energy = np.zeros(kernels.N_ENERGY)
        self.got = 0

    def arguments(self, clock) -> tuple:
        """integrate's arguments for the next chunk."""
        return (*self.fixed, kernels.tail(self.hist, self.got), clock, self.energy)

    def result(self, dt: float, n_steps: int) -> "DynamicsResult":
        """The run's DynamicsResult."""
        h, got = self.hist, self.got
        return DynamicsResult(times=h.times[:got], positions=h.positions[:got], twist=h.twist[:got],
                              curvature=h.curvature[:got], twist_density=h.twist_density[:got],
                              energies=h.energies[:got], final=self.state, dt=dt, n_steps=n_steps)


def simulate(rod: Rod, boundary=(), *, duration: float | None = None, n_steps: int | None = None,
             dt: float = 1e-6, sample_interval: "float | str | None" = "auto", t0: float = 0.0,
             check_every: int = 100) -> DynamicsResult:
    """Integrate the rod (copied, not changed) under the boundary conditions for duration [s] or
    n_steps steps of dt [s], sampling every sample_interval [s] ('auto', the default: about 100
    samples; None: every step)."""
    dt, n_steps, sample_every, n_samples = run_length(rod, dt, duration, n_steps, sample_interval,
                                                      check_every)
    run = _Run(rod, boundary, n_samples)
    driver = Driver(dt, sample_every, t0, check_every)
    step = 0
    while step < n_steps:  # in chunks, so that Ctrl-C is seen between them
        call = driver.call(run.state, run.arguments, step, driver.target(step, n_steps, run.state.n_vertices),
                           step > 0)
        run.got += call.n_samples
        step = call.step
    return run.result(dt, n_steps)


def simulate_many(rods, boundary=(), *, boundaries=None, duration: float | None = None,
                  n_steps: int | None = None, dt: float = 1e-6, sample_interval: "float | str | None" = "auto",
                  t0: float = 0.0, check_every: int = 100, threads: bool = False) -> list[DynamicsResult]:
    """simulate for an ensemble of rods (R, each copied) under one boundary (or boundaries: one per
    rod), all with the same steps: one compiled call per chunk of steps runs them all, so the
    Python cost of a call is paid once; threads=True spreads the rods over numba's threads
    (prange; numba.set_num_threads sets how many). The results equal simulate's, rod by rod."""
    rods = list(rods)
    if not rods:
        raise ParameterError("rods must hold at least one rod")
    if boundaries is None:
        boundaries = [boundary] * len(rods)
    elif len(boundaries) != len(rods):
        raise ParameterError(f"boundaries must give one set of conditions per rod ({len(rods)}), got {len(boundaries)}")
    if len({rod.model.name for rod in rods}) > 1:
        raise ParameterError("rods must all be of one rod model to run in one compiled call")
    lengths = [run_length(rod, dt, duration, n_steps, sample_interval, check_every) for rod in rods]
    dt, n_steps, sample_every, _ = lengths[0]
    check_plan(dynamics_plan(sum(rod.n_vertices for rod in rods), dt, n_steps, sample_every))  # all together
    runs = [_Run(rod, conditions, n) for rod, conditions, (_, _, _, n) in zip(rods, boundaries, lengths)]
    driver = Driver(dt, sample_every, t0, check_every)
    vertices = sum(run.state.n_vertices for run in runs)
    states = [run.state for run in runs]
    step = 0
    while step < n_steps:
        target = driver.target(step, n_steps, vertices)
        calls = driver.call_each(states, lambda k, clock: runs[k].arguments(clock), step, target, step > 0,
                                 threads)
        for run, call in zip(runs, calls):
            run.got += call.n_samples
        step = target
    return [run.result(dt, n_steps) for run in runs]


def elastic_state(rod: Rod, boundary=()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forces (M, 3) [N], torques (M-1,) [N m] and energies (stretch, bend, twist) [J] of the rod as it is."""
    bc = assemble(rod, boundary)
    force = np.zeros((rod.n_vertices, 3))
    torque = np.zeros(rod.n_links)
    energy = np.zeros(kernels.N_ENERGY)
    kernels.internal_forces(rod.geometry(), kernels.constants(rod.material).stiffness,
                            kernels.boundary(bc), force, torque, energy)
    return force, torque, energy[2:5].copy()


def twist_density(rod: Rod, boundary=()) -> np.ndarray:
    """Twist density at each vertex (M,) [rad/m], including the rotary-stage ends."""
    bc = assemble(rod, boundary)
    own = getattr(rod.model, "joint_measures", None)  # a model's own measures (the DER's are below)
    if own is not None:
        return own(rod, bc)[1]
    curvature = np.zeros(rod.n_vertices)
    density = np.zeros(rod.n_vertices)
    kernels.joint_measures(rod.geometry(), kernels.boundary(bc), curvature, density)
    return density
