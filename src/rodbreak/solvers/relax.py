"""Dynamic relaxation: a rod of any rod model brought to rest at the equilibrium nearest its state,
under its boundary conditions, by its own dynamics with an artificial viscous damping.

The rod moves under simulate (its model's compiled loop) in chunks of CHUNK_PERIODS of its lowest
bending period; after each, every velocity of its state (the fields of the model's motion
container in m/s and rad/s) is scaled by exp(-omega_1 t_chunk): a mass-proportional damping at
the rate of the lowest bending mode omega_1, which damps every mode alike, so the kinetic energy
falls by about e^-2 per 1 / omega_1 whatever the model's stiff modes (Day 1965; Underwood,
"Dynamic relaxation", 1983). A rod model without statics of its own (or a state taken over from
another model: RodModel.adopt) gets its equilibrium this way.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import ParameterError, require_positive
from .dynamics import simulate

#: chunk of one simulate call (between two dampings), as a fraction of the lowest bending period
CHUNK_PERIODS = 0.02
#: samples per chunk (where the kinetic energy's peak is looked for)
CHUNK_SAMPLES = 10
#: longest relaxation, in lowest bending periods
MAX_PERIODS = 200.0


def _damp(rod, factor: float) -> None:
    """Scale every velocity and angular velocity of the rod's state by factor (in place)."""
    for f in rod.model.state.in_container("motion"):
        if f.unit in ("m/s", "rad/s"):
            getattr(rod, f.name)[...] *= factor


def held_still(boundary) -> tuple:
    """The boundary conditions with their ends held where they are: prescribed velocities and twist
    rates set to zero (a relaxation's ends must not move on)."""
    out = []
    for condition in boundary:
        changes = {name: value for name, value in (("velocity", (0.0, 0.0, 0.0)), ("twist_rate", 0.0))
                   if hasattr(condition, name)}
        out.append(dataclasses.replace(condition, **changes) if changes else condition)
    return tuple(out)


def relax(rod, boundary=(), *, tol: float = 1e-10, dt: float | None = None,
          max_periods: float = MAX_PERIODS):
    """A copy of the rod at rest at the equilibrium its state falls into under the boundary
    conditions, their ends held still (held_still); damped until the largest kinetic energy of a
    chunk is below tol times the elastic energy (or 1e-30 J); dt defaults to 0.8 of the model's
    stable step. Returns (rod, chunks taken); ParameterError naming max_periods if it has not
    settled by then."""
    tol = require_positive("tol", tol)
    mat = rod.material
    step = 0.8 * rod.model.stable_time_step(rod) if dt is None else require_positive("dt", dt, "s")
    period = 2.0 * math.pi / mat.bending_mode_frequency(1)
    n_steps = max(CHUNK_SAMPLES, int(CHUNK_PERIODS * period / step))
    decay = math.exp(-mat.bending_mode_frequency(1) * n_steps * step)
    state = rod.copy()
    _damp(state, 0.0)
    boundary = held_still(boundary)
    for chunk in range(1, int(max_periods / CHUNK_PERIODS) + 1):
        run = simulate(state, boundary, n_steps=n_steps, dt=step, sample_interval=n_steps * step / CHUNK_SAMPLES)
        kinetic = run.energy("kinetic")
        elastic = float(run.energy("elastic")[-1])
        state = run.final
        if float(np.max(kinetic)) <= max(tol * elastic, 1e-30):
            _damp(state, 0.0)
            return state, chunk
        _damp(state, decay)
    raise ParameterError(f"max_periods must be more than {max_periods:g} lowest bending periods for the rod to "
                         "settle (dynamic relaxation did not bring it to rest)")
