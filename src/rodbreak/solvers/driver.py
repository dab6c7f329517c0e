"""One time-integration driver for every run of a rod model's compiled loop: plain dynamics
(simulate, simulate_many, and through simulate the snap follower of statics) and cascades.

It owns what every run needs: the clock of each call, the chunks (the compiled loop returns to
Python every CHUNK_VERTEX_STEPS vertex-steps, so that Ctrl-C and SIGTERM are seen within a
fraction of a second), the one meaning of a sample interval (sample_steps), and the blow-up
check (a status other than OK, STOPPED or OPENED raises SimulationError with the step, the time
and the likely cause).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..rods.der import kernels
from ..errors import ParameterError, require_positive

#: vertex-steps of one call of the compiled loop (about 0.15 s of work)
CHUNK_VERTEX_STEPS = 2_000_000
#: samples of a run whose sample interval is "auto"
AUTO_SAMPLES = 100
#: steps between blow-up checks
CHECK_EVERY = 100


class SimulationError(RuntimeError):
    """A run produced non-finite or exploded values; the message names the step, time and remedy."""


def chunk_steps(n_vertices: int) -> int:
    """Steps per call of the compiled loop for a rod (or rods) of n_vertices in all."""
    return max(1000, CHUNK_VERTEX_STEPS // max(1, n_vertices))


def sample_steps(dt: float, n_steps: int, sample_interval: "float | str | None") -> int:
    """Steps between samples: sample_interval [s] rounded to whole steps (at least 1); None: every
    step; 'auto': about AUTO_SAMPLES samples over the n_steps of the run."""
    if sample_interval is None:
        return 1
    if isinstance(sample_interval, str):
        if sample_interval != "auto":
            raise ParameterError(f"sample_interval must be a time > 0 s, 'auto' or None (every step), "
                                 f"got {sample_interval!r}")
        return max(1, int(n_steps) // AUTO_SAMPLES)
    return max(1, int(round(require_positive("sample_interval", sample_interval, "s") / dt)))


def blow_up_message(what: str, status: int, step: int, time: float, dt: float, rod) -> str:
    """One line on a blown-up run: which quantity blew up and the likely cause."""
    quantity = ("positions became non-finite" if status == kernels.STATUS_NONFINITE
                else f"an edge strain passed {kernels.MAX_STRAIN:g}")
    limit = rod.model.stable_time_step(rod)
    if dt > 0.9 * limit:
        cause = (f"dt = {dt:.3g} s is at the stability limit {limit:.3g} s: use a smaller dt "
                 "(or leave it unset to have it chosen)")
    else:
        cause = (f"not the time step (dt = {dt:.3g} s is {dt / limit:.2g} of the stability limit): "
                 "check the boundary conditions and that the initial state is near equilibrium")
    return f"{what} blew up at step {step} (t = {time:.6g} s): {quantity}; likely cause: {cause}"


@dataclass(frozen=True)
class Call:
    """What one call of the compiled loop returned: status, the global step it ended at, the
    samples it wrote, and the crack (vertex, stress [Pa]) or opened crack (vertex = its index)."""

    status: int
    step: int
    n_samples: int
    vertex: int
    stress: float


@dataclass(frozen=True)
class Driver:
    """The clock of a run: time step dt [s], time t0 [s] of global step 0, samples every
    sample_every steps, blow-up checks every check_every; what names the run in errors."""

    dt: float
    sample_every: int
    t0: float = 0.0
    check_every: int = CHECK_EVERY
    what: str = "simulation"

    def clock(self, step: int, target: int, skip_entry_sample: bool) -> kernels.Clock:
        """The Clock of a call from global step `step` to `target`."""
        return kernels.clock(self.t0, self.dt, step, target, self.sample_every, self.check_every,
                             skip_entry_sample)

    def target(self, step: int, end: int, n_vertices: int) -> int:
        """The step the next call stops at on the way to `end`: a chunk on."""
        return min(end, step + chunk_steps(n_vertices))

    def check(self, status: int, step: int, rod, what: str | None = None) -> None:
        """SimulationError if the status says the run blew up (OK, STOPPED and OPENED pass)."""
        if status not in (kernels.STATUS_OK, kernels.STATUS_STOPPED, kernels.STATUS_OPENED):
            raise SimulationError(blow_up_message(what or self.what, status, step,
                                                  self.t0 + step * self.dt, self.dt, rod))

    def call(self, rod, arguments: Callable[[kernels.Clock], tuple], step: int, target: int,
             skip_entry_sample: bool) -> Call:
        """One call of the rod model's compiled loop (integrate) from step to target; arguments
        builds integrate's arguments around the clock; blow-ups raise (check)."""
        clock = self.clock(step, target, skip_entry_sample)
        status, step, n_samples, vertex, stress = rod.model.compiled().integrate(*arguments(clock))
        self.check(status, step, rod)
        return Call(int(status), int(step), int(n_samples), int(vertex), float(stress))

    def call_each(self, rods: list, arguments: Callable[[int, kernels.Clock], tuple], step: int,
                  target: int, skip_entry_sample: bool, threads: bool = False) -> list[Call]:
        """One call of integrate_each (threads: integrate_each_threaded) for every rod, from step to
        target; arguments(k, clock) builds rod k's; blow-ups raise, naming the rod."""
        from numba.typed import List

        compiled = rods[0].model.compiled()
        loop = compiled.integrate_each_threaded if threads else compiled.integrate_each
        clock = self.clock(step, target, skip_entry_sample)
        calls = List([arguments(k, clock) for k in range(len(rods))])
        out = np.zeros((len(rods), 5))
        loop(calls, out)
        results = [Call(int(row[0]), int(row[1]), int(row[2]), int(row[3]), float(row[4])) for row in out]
        for k, (rod, result) in enumerate(zip(rods, results)):
            self.check(result.status, result.step, rod, f"{self.what} of rod {k}")
        return results
